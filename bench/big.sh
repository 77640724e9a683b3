#!/bin/sh
# mkmip on a 32768^2 texture in bounded memory, beside its 8192^2 run and
# maketx: the inputs are made in bands by texkit_bench_big (OpenEXR's
# Kerner lat-long resampled up with film grain, half RGB, tiled zip), so
# making them needs a few MB; the figures are the peak and time per texel
# of mkmip to EXR and to BC7 KTX2, of mksat's table and of bump2normal's
# periodic normal map (goal: at most 4 GiB at 32K, time per texel within
# 1.5x of 8K's; the float table of a 32K input is a 7.8 GB file, the
# normal map 4 GB: mind the disk).
#   sh bench/big.sh               (BIG=16384 for a shorter run; RUNS=1 default)
#   MAKETX_BIG=1 sh bench/big.sh  also runs maketx on the big input, under a
#                                 20 GiB address-space limit (it holds the
#                                 image whole as float)
RUNS=${RUNS:-1}
. "$(dirname "$0")/lib.sh"
need maketx
BIG=${BIG:-32768}
SRC="$ROOT/../shared/data/openexr-images/KernerEnvLatLong.exr"
[ -f "$SRC" ] || { echo "bench: needs $SRC (the shared test data)" >&2; exit 1; }
GEN="$TEXKIT_BIN/texkit_bench_big"
[ -x "$GEN" ] || { echo "bench: build texkit_bench_big first (cmake --build build)" >&2; exit 1; }

echo "mkmip at 8192^2 and ${BIG}^2 (half RGB EXR in, tiled zip MIP EXR out), $RUNS run(s)"
echo "machine: $(machine)"
printf '%-34s %9s %10s %12s\n' "command" "seconds" "peak MiB" "ns/texel"
row() { # LABEL SIZE
    printf '%-34s %9s %10d %12s\n' "$1" "$SECONDS_MEDIAN" "$((KB_MEDIAN / 1024))" \
        "$(awk -v t="$SECONDS_MEDIAN" -v s="$2" 'BEGIN { printf "%.1f", t * 1e9 / (s * s) }')"
}
for size in 8192 "$BIG"; do
    in="$BENCH_TMP/in$size.exr"
    measure "make $size" "$GEN" "$SRC" "$size" "$in"
    row "make the ${size}^2 input" "$size"
    measure "mkmip $size" "$TEXKIT_BIN/mkmip" "$in" -o "$BENCH_TMP/out.exr"
    row "mkmip ${size}^2" "$size"
    eval "t_$size=$SECONDS_MEDIAN kb_$size=$KB_MEDIAN"
    measure "mkmip bc7 $size" "$TEXKIT_BIN/mkmip" --gpu-format bc7 "$in" \
        -o "$BENCH_TMP/out.ktx2"
    row "mkmip --gpu-format bc7 ${size}^2" "$size"
    eval "g_$size=$SECONDS_MEDIAN gkb_$size=$KB_MEDIAN"
    rm -f "$BENCH_TMP/out.ktx2"
    measure "mksat $size" "$TEXKIT_BIN/mksat" "$in" -o "$BENCH_TMP/sat.exr"
    row "mksat ${size}^2" "$size"
    eval "s_$size=$SECONDS_MEDIAN skb_$size=$KB_MEDIAN"
    rm -f "$BENCH_TMP/sat.exr"
    measure "bump2normal $size" "$TEXKIT_BIN/bump2normal" --wrap periodic \
        --kernel sobel "$in" -o "$BENCH_TMP/n.exr"
    row "bump2normal ${size}^2" "$size"
    eval "n_$size=$SECONDS_MEDIAN nkb_$size=$KB_MEDIAN"
    rm -f "$BENCH_TMP/n.exr"
    if [ "$size" = 8192 ] || [ "${MAKETX_BIG:-0}" = 1 ]; then
        (ulimit -v 20971520 && measure "maketx $size" maketx "$in" -o "$BENCH_TMP/maketx.exr" \
            && row "maketx ${size}^2" "$size") 2>/dev/null \
            || echo "maketx ${size}^2: failed under a 20 GiB address-space limit"
        rm -f "$BENCH_TMP/maketx.exr"
    fi
    rm -f "$BENCH_TMP/out.exr"
    [ "$size" = 8192 ] && rm -f "$in"
done
eval "t_big=\$t_$BIG kb_big=\$kb_$BIG g_big=\$g_$BIG gkb_big=\$gkb_$BIG s_big=\$s_$BIG skb_big=\$skb_$BIG n_big=\$n_$BIG nkb_big=\$nkb_$BIG"
echo
echo "mkmip ${BIG}^2: peak $((kb_big / 1024)) MiB (goal <= 4096), time per texel $(awk -v a="$t_big" -v b="$t_8192" -v s="$BIG" 'BEGIN { printf "%.2f", (a / (s * s)) / (b / (8192 * 8192)) }')x the 8K run's (goal <= 1.5)"
echo "mkmip --gpu-format bc7 ${BIG}^2: peak $((gkb_big / 1024)) MiB (goal <= 4096), time per texel $(awk -v a="$g_big" -v b="$g_8192" -v s="$BIG" 'BEGIN { printf "%.2f", (a / (s * s)) / (b / (8192 * 8192)) }')x the 8K run's (goal <= 1.5)"
echo "mksat ${BIG}^2: peak $((skb_big / 1024)) MiB (goal <= 4096), time per texel $(awk -v a="$s_big" -v b="$s_8192" -v s="$BIG" 'BEGIN { printf "%.2f", (a / (s * s)) / (b / (8192 * 8192)) }')x the 8K run's (goal <= 1.5)"
echo "bump2normal ${BIG}^2: peak $((nkb_big / 1024)) MiB (goal <= 4096), time per texel $(awk -v a="$n_big" -v b="$n_8192" -v s="$BIG" 'BEGIN { printf "%.2f", (a / (s * s)) / (b / (8192 * 8192)) }')x the 8K run's (goal <= 1.5)"
