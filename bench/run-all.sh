#!/bin/sh
# Every side-by-side benchmark, one after the other, then one summary: each
# line in which a benchmark states its ratio against its goal. The full
# output of each is kept in bench-logs/ (or $BENCH_LOGS).
#   sh bench/run-all.sh            (RUNS=5 for steadier medians)
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
LOGS=${BENCH_LOGS:-bench-logs}
mkdir -p "$LOGS"
summary=""
for b in mkmip udim bump2normal mksat envmap diffuse ibl texfilter texrender gpu; do
    echo "== $b" >&2
    sh "$HERE/$b.sh" | tee "$LOGS/$b.txt" >&2
    summary="$summary$(grep -i 'goal' "$LOGS/$b.txt" | sed "s/^/$b: /")
"
done
echo
echo "texkit benchmarks on $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1), $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f", $2/1048576}' /proc/meminfo) GiB:"
printf '%s' "$summary"
