#!/usr/bin/env bash
# The node's latency over DDS on loopback (issue 28): `formctl ros2 node
# --lockstep` against `formctl ros2 robots --lockstep`, in a network
# namespace of its own, for 7 and 50 robots, with and without the
# centralized barrier. The node reports each step's latency from taking its
# last pose off DDS to handing its last command to DDS; the robots report
# the round trip (last pose published -> last command received), which adds
# both DDS deliveries. Writes one line per case (median and p99, us) to OUT
# and to stdout, after a header with the binary, its build profile (from
# its directory), the date and `uptime` (the load), and `uptime` again at
# the end.
#
#   bench/ros2-latency.sh [FORMCTL] [STEPS] [OUT]
#
# e.g. `cargo build --release -p formctl-cli` then
# `bench/ros2-latency.sh target/release/formctl 300`.
set -euo pipefail
cd "$(dirname "$0")/.."
F=${1:-target/release/formctl}
STEPS=${2:-300}
OUT=${3:-bench/ros2-latency.txt}
case "$F" in
    *target/release/*) profile="release" ;;
    *target/debug/*) profile="dev or test (target/debug)" ;;
    *) profile="unknown (not under target/release or target/debug)" ;;
esac
cases=(
    "7 none scenarios/robotarium.toml --set safety.barrier=none"
    "7 centralized scenarios/robotarium.toml"
    "50 none scenarios/paper-sampled.toml --set formation.preset=polygon --set formation.count=50 --set formation.radius=3"
    "50 centralized scenarios/paper-sampled.toml --set formation.preset=polygon --set formation.count=50 --set formation.radius=3 --set safety.barrier=centralized --set safety.safety_radius=0.1"
)
{
    echo "# $(date -u +%FT%TZ) $("$F" --version), binary $F, build profile: $profile, $(nproc) cores, steps: $STEPS"
    echo "# uptime before: $(uptime)"
} | tee "$OUT"
for c in "${cases[@]}"; do
    read -r n barrier file sets <<<"$c"
    out=$(unshare -rn sh -c '
        ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo || exit 1
        F=$1; shift; STEPS=$1; shift
        timeout 300 "$F" ros2 robots "$@" --lockstep --steps "$STEPS" --set simulation.duration=1000 2>&1 & r=$!
        timeout 300 "$F" ros2 node "$@" --lockstep --steps "$((STEPS + 1))" --set simulation.duration=1000 2>&1; n=$?
        wait $r; m=$?; [ $n -eq 0 ] && [ $m -eq 0 ]
    ' sh "$F" "$STEPS" "$file" $sets) || {
        echo "ros2-latency: the case N=$n barrier=$barrier failed:" >&2
        echo "$out" >&2
        exit 1
    }
    node=$(grep -o 'median [0-9.]* us, p99 [0-9.]* us' <<<"$(grep 'ros2 node: latency' <<<"$out")")
    trip=$(grep -o 'median [0-9.]* us, p99 [0-9.]* us' <<<"$(grep 'ros2 robots: round trip' <<<"$out")")
    echo "N=$n barrier=$barrier node: $node; round trip: $trip" | tee -a "$OUT"
done
echo "# uptime after: $(uptime)" | tee -a "$OUT"
