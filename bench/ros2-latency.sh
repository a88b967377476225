#!/usr/bin/env bash
# The node's latency over DDS on loopback (issue 28): `formctl ros2 node
# --lockstep` against `formctl ros2 robots --lockstep`, in a network
# namespace of its own, for 7 and 50 robots, with and without the
# centralized barrier. The node reports each step's latency from taking its
# last pose off DDS to handing its last command to DDS; the robots report
# the round trip (last pose published -> last command received), which adds
# both DDS deliveries. Prints one line per case (median and p99, us).
#
#   bench/ros2-latency.sh [FORMCTL] [STEPS]
set -euo pipefail
cd "$(dirname "$0")/.."
F=${1:-target/debug/formctl}
STEPS=${2:-300}
cases=(
    "7 none scenarios/robotarium.toml --set safety.barrier=none"
    "7 centralized scenarios/robotarium.toml"
    "50 none scenarios/paper-sampled.toml --set formation.preset=polygon --set formation.count=50 --set formation.radius=3"
    "50 centralized scenarios/paper-sampled.toml --set formation.preset=polygon --set formation.count=50 --set formation.radius=3 --set safety.barrier=centralized --set safety.safety_radius=0.1"
)
echo "# $(date -u +%FT%TZ) $("$F" --version) load: $(cut -d' ' -f1-3 /proc/loadavg) steps: $STEPS"
for c in "${cases[@]}"; do
    read -r n barrier file sets <<<"$c"
    out=$(unshare -rn sh -c '
        ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo || exit 1
        F=$1; shift; STEPS=$1; shift
        timeout 300 "$F" ros2 robots "$@" --lockstep --steps "$STEPS" --set simulation.duration=1000 2>&1 & r=$!
        timeout 300 "$F" ros2 node "$@" --lockstep --steps "$((STEPS + 1))" --set simulation.duration=1000 2>&1; n=$?
        wait $r; m=$?; [ $n -eq 0 ] && [ $m -eq 0 ]
    ' sh "$F" "$STEPS" "$file" $sets)
    node=$(grep -o 'median [0-9.]* us, p99 [0-9.]* us' <<<"$(grep 'ros2 node: latency' <<<"$out")")
    trip=$(grep -o 'median [0-9.]* us, p99 [0-9.]* us' <<<"$(grep 'ros2 robots: round trip' <<<"$out")")
    echo "N=$n barrier=$barrier node: $node; round trip: $trip"
done
