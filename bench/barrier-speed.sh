#!/usr/bin/env bash
# The centralized barrier's cost in `formctl run` (issue 28): the CPU time
# (user + sys, getrusage of the child) of a run, per control step, for 7 robots
# (scenarios/robotarium.toml: 6060 steps, 21 pair rows, the robots' limits)
# and 50 (paper-sampled as a 50-gon, safety radius 0.1: 300 steps, 1225
# pair rows, a pair inside the radius at t = 0 so no row is pruned), each
# with and without the barrier, best of REPEATS. Appends one line per case
# to OUT after a header with LABEL (e.g. the commit the binary was built
# from), the binary and `uptime`.
#
#   bench/barrier-speed.sh FORMCTL LABEL [REPEATS] [OUT]
set -euo pipefail
cd "$(dirname "$0")/.."
F=${1:?the formctl binary}
LABEL=${2:?a label, e.g. the commit}
REPEATS=${3:-3}
OUT=${4:-bench/barrier-speed.txt}
S50="--set formation.preset=polygon --set formation.count=50 --set formation.radius=3 --set safety.safety_radius=0.1 --set simulation.duration=30"
cases=(
    "7 centralized 6060 scenarios/robotarium.toml"
    "7 none 6060 scenarios/robotarium.toml --set safety.barrier=none"
    "50 centralized 300 scenarios/paper-sampled.toml $S50 --set safety.barrier=centralized"
    "50 none 300 scenarios/paper-sampled.toml $S50 --set safety.barrier=none"
)
echo "# $(date -u +%FT%TZ) $LABEL: $F ($("$F" --version)); uptime: $(uptime)" | tee -a "$OUT"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for c in "${cases[@]}"; do
    read -r n barrier steps file sets <<<"$c"
    best=""
    for _ in $(seq "$REPEATS"); do
        # shellcheck disable=SC2086
        cpu=$(python3 -c 'import resource, subprocess, sys
subprocess.run(sys.argv[1:], check=True)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print(f"{r.ru_utime + r.ru_stime:.4f}")' "$F" run "$file" $sets --out "$dir/run" --no-plots --quiet)
        if [ -z "$best" ] || awk -v a="$cpu" -v b="$best" 'BEGIN { exit !(a < b) }'; then best=$cpu; fi
    done
    per=$(awk -v t="$best" -v s="$steps" 'BEGIN { printf "%.1f", t / s * 1e6 }')
    echo "$LABEL N=$n barrier=$barrier steps=$steps cpu_s=$best us_per_step=$per" | tee -a "$OUT"
done
