#!/usr/bin/env bash
# Are this machine's two cores independent? Runs criterion's roofline
# kernel (the sampled law's arithmetic, AVX-512 when the CPU has it, else
# AVX2) pinned to core 0 alone, then on cores 0 and 1 at once, in cache
# (4096 agents) and out of it (2^21). Equal times mean the cores share
# neither vector units nor memory bandwidth for this kernel.
#
#   bash bench/cores.sh OUT.txt
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
out=${1:?usage: bench/cores.sh OUT.txt}
cargo bench -p formctl-sim --bench engines --no-run >&2
bin=$(ls -t target/release/deps/engines-* | grep -v '\.d$' | head -1)
level=avx2
grep -qw avx512f /proc/cpuinfo && level=avx512
bench() { # cpu case
  taskset -c "$1" "$bin" --bench "^roofline/$level/$2\$" --noplot 2>/dev/null |
    awk -v c="$1" '/time:/ && !done { sub(/^.*time: */, ""); print "cpu" c " " $0; done = 1 }'
}
{
  echo "# $(date -u -Iseconds) $(git rev-parse --short HEAD) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores; uptime: $(uptime)"
  for n in 4096 2097152; do
    echo "roofline/$level/$n alone: $(bench 0 "$n")"
    bench 0 "$n" >"$out.a" &
    bench 1 "$n" >"$out.b"
    wait
    echo "roofline/$level/$n both at once: $(cat "$out.a"); $(cat "$out.b")"
  done
  rm -f "$out.a" "$out.b"
} | tee "$out"
