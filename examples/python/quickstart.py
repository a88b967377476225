"""The paper's scenario under both laws: radial and spacing errors (Fig. 2(b), (d))."""
import sys
from pathlib import Path

import matplotlib.pyplot as plt

import formctl

sc = formctl.Scenario.load(Path(__file__).parents[2] / "scenarios/paper-continuous.toml")
fig, ax = plt.subplots(2, 2, figsize=(11, 6), sharex=True, constrained_layout=True)
for col, mode in enumerate(["continuous", "sampled"]):
    res = formctl.run(sc, mode=mode)  # sampled: h = simulation.period = 0.1
    ax[0, col].plot(res.t, res.radial_error)
    ax[0, col].set(title=f"{mode} law", ylabel=r"$\rho_i - R_i$")
    ax[1, col].plot(res.t, res.spacing_error)
    ax[1, col].set(xlabel="t (s)", ylabel=r"$\hat\alpha_{ij} - d_{ij}$ (rad)")
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "quickstart.png", dpi=120)
plt.show()
