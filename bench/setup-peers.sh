#!/usr/bin/env bash
# Installs the peers of the study benchmarks into a virtual environment
# under target/ (NumPy for the batched NumPy peer, JAX on the CPU for the
# jit + vmap peer, diffrax for the continuous one), from PyPI, once; prints
# the venv's python. See BENCHMARKS.md, "Studies".
#
#   PY=$(bash bench/setup-peers.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${PEERS_VENV:-$root/target/peers-venv}
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv" >&2
fi
if ! "$venv/bin/python" -c 'import numpy, jax, diffrax' 2>/dev/null; then
  "$venv/bin/pip" install --quiet --disable-pip-version-check numpy 'jax[cpu]' diffrax >&2
fi
echo "$venv/bin/python"
