#!/bin/sh
# mkmip against maketx, side by side, on the same 4096x4096 float RGB EXR
# (tiled zip EXR out, same filter), with a plain oiiotool copy as the I/O
# floor; then mkmip's cost growth from 1K to 8K.
#   sh bench/mkmip.sh            (RUNS=5 for steadier medians)
. "$(dirname "$0")/lib.sh"
need maketx oiiotool idiff
SIZE=${SIZE:-4096}
IN="$BENCH_TMP/photo.exr"
make_photo "$IN" "$SIZE"

echo "mkmip vs maketx: ${SIZE}x${SIZE} float RGB EXR -> tiled zip MIP EXR, median of $RUNS"
echo "machine: $(machine)"
printf '%-28s %9s %9s %9s\n' "command" "seconds" "peak MiB" "file MB"
row() { # LABEL [OUTPUT]
    printf '%-28s %9s %9d %9s\n' "$1" "$SECONDS_MEDIAN" "$((KB_MEDIAN / 1024))" \
        "$([ -n "${2:-}" ] && awk -v b="$(wc -c <"$2")" 'BEGIN { printf "%.1f", b / 1e6 }')"
}

measure copy oiiotool "$IN" -o "$BENCH_TMP/copy.exr"
row "oiiotool copy (I/O floor)"; floor_s=$SECONDS_MEDIAN
for f in box lanczos3; do
    measure "maketx $f" maketx --filter "$f" "$IN" -o "$BENCH_TMP/maketx-$f.exr"
    row "maketx --filter $f" "$BENCH_TMP/maketx-$f.exr"; mk_s=$SECONDS_MEDIAN; mk_kb=$KB_MEDIAN
    measure "mkmip $f" "$TEXKIT_BIN/mkmip" --filter "$f" "$IN" -o "$BENCH_TMP/mkmip-$f.exr"
    row "mkmip --filter $f" "$BENCH_TMP/mkmip-$f.exr"; mm_s=$SECONDS_MEDIAN; mm_kb=$KB_MEDIAN
    eval "speed_$f=$(ratio "$mk_s" "$mm_s")"
    eval "mem_$f=$(ratio "$mm_kb" "$mk_kb")"
    eval "floor_$f=$(ratio "$mm_s" "$floor_s")"
done
# ZIP on every chunk (an explicit level): what the default's sampling of
# each group (chunks stored as they are where ZIP saves under 3%) saves.
measure "mkmip zip:4" "$TEXKIT_BIN/mkmip" --filter box --compression zip:4 "$IN" -o "$BENCH_TMP/mkmip-zip4.exr"
row "mkmip box --compression zip:4" "$BENCH_TMP/mkmip-zip4.exr"
if idiff -a -fail 1e-4 -failrelative 1e-4 "$BENCH_TMP/maketx-box.exr" "$BENCH_TMP/mkmip-box.exr" >/dev/null 2>&1; then
    same="yes"
else
    same="NO"
fi
echo
echo "box:      mkmip is ${speed_box}x faster than maketx (goal >= 4), peak memory ${mem_box}x maketx's (goal <= 1), ${floor_box}x the copy floor"
echo "lanczos3: mkmip is ${speed_lanczos3}x faster than maketx (goal >= 4), peak memory ${mem_lanczos3}x maketx's (goal <= 1)"
echo "box levels equal maketx's within 1e-4: $same"

echo
echo "mkmip --filter box, cost growth (time per megatexel should stay flat):"
printf '%-10s %9s %9s %12s\n' "size" "seconds" "peak MiB" "s/Mtexel"
for s in 1024 2048 4096 8192; do
    make_photo "$BENCH_TMP/g.exr" "$s"
    measure "mkmip $s" "$TEXKIT_BIN/mkmip" "$BENCH_TMP/g.exr" -o "$BENCH_TMP/g.tx.exr"
    printf '%-10s %9s %9d %12s\n' "${s}x$s" "$SECONDS_MEDIAN" "$((KB_MEDIAN / 1024))" \
        "$(awk -v t="$SECONDS_MEDIAN" -v s="$s" 'BEGIN { printf "%.4f", t / (s * s / 1e6) }')"
    rm -f "$BENCH_TMP/g.exr" "$BENCH_TMP/g.tx.exr"
done
