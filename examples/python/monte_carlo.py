"""Monte Carlo: how often does the sampled law reach the paper's formation?

Sweeps the sampling period h of the paper's sampled scenario over 100 random
starts each (seeds 0..99 of its square of half-width 3), into pandas, and
plots the share of runs that converged against h, with Theorem 2's
sufficient bound h_max marked. Two facts of the README show up: only starts
whose alphahat winding matches the formation can converge at all (about 4 in
10), and the sampled loop settles at a radius rho*_i a little off R_i (by
O(h)), so a run counts as converged when both errors stay below 0.05.
"""
import sys
from pathlib import Path

import matplotlib.pyplot as plt

import formctl

sc = formctl.Scenario.load(Path(__file__).parents[2] / "scenarios/paper-sampled.toml")
sc = sc.with_values({"simulation.tolerance": 0.05})
periods = [0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.18]
table = formctl.sweep(sc, vary={"simulation.period": periods}, seeds=range(100))

by_h = table.groupby("simulation.period")
summary = by_h.agg(converged=("converged", "mean"), diverged=("diverged", lambda d: d.notna().mean()),
                   median_time=("convergence_time", "median"))
summary["among_reachable"] = table[table["winding_ok"]].groupby("simulation.period")["converged"].mean()
print(f"{len(table)} runs, {table['wall_time_s'].sum():.2f} s of simulation in all")
print(summary.round(3).to_string())

h_max = formctl.check(sc)["bounds"]["h_max_paper"]
fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
ax.plot(summary.index, summary["converged"], "o-", label="all starts")
ax.plot(summary.index, summary["among_reachable"], "s--", label="starts with the formation's winding")
ax.plot(summary.index, summary["diverged"], "x:", label="diverged")
ax.axvline(h_max, color="gray", linestyle=":", label=f"Theorem 2's $h_{{max}}$ = {h_max:.4f}")
ax.set(xlabel="sampling period h (s)", ylabel="share of runs", ylim=(-0.02, 1.02),
       title="paper-sampled: success rate against h (100 seeds each)")
ax.legend()
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "monte_carlo.png", dpi=120)
plt.show()
