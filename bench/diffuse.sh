#!/bin/sh
# diffuse-convolve beside OpenEXR's brute-force blur (exrenvmap -b, E/pi
# units), in one run:
#   256x128 lat-long in, 64x32 out: --method exact and --method sh
#   4096x2048 lat-long in: --method sh and --method exact (64x32 out)
#   beside just reading the input
# and the accuracy figures: SH against exact, both against exrenvmap.
# Input: OpenEXR's Kerner lat-long photograph (shared/) when present, else a
# synthetic scene; float RGB, zip.
#   sh bench/diffuse.sh
. "$(dirname "$0")/lib.sh"
need oiiotool exrenvmap
SMALL="$BENCH_TMP/small.exr"
BIG="$BENCH_TMP/big.exr"
make_latlong "$SMALL" 256 float
make_latlong "$BIG" 4096 float
T="$TEXKIT_BIN/diffuse-convolve"
echo "diffuse-convolve, median of $RUNS; machine: $(machine)"
printf '%-58s %9s %9s\n' "command" "seconds" "peak MiB"
row() { printf '%-58s %9s %9d\n' "$1" "$SECONDS_MEDIAN" "$((KB_MEDIAN / 1024))"; }

measure exr exrenvmap -b -l -w 64 "$SMALL" "$BENCH_TMP/e.exr"
row "exrenvmap -b -l -w 64 (256x128 in)"; exr_s=$SECONDS_MEDIAN
measure exact "$T" --method exact --width 64 "$SMALL" -o "$BENCH_TMP/x.exr"
row "diffuse-convolve --method exact --width 64"; x_s=$SECONDS_MEDIAN
measure sh "$T" --width 64 "$SMALL" -o "$BENCH_TMP/s.exr"
row "diffuse-convolve --method sh --width 64"
echo "exact: $(ratio "$exr_s" "$x_s")x faster than exrenvmap -b (goal >= 10)"

# mean and max of |a - b| / b over the map's RGB
relerr() {
    oiiotool "$1" --ch R,G,B "$2" --ch R,G,B --absdiff "$2" --ch R,G,B --div --printstats |
        awk '/Stats Avg/ { a = ($3 + $4 + $5) / 3 } /Stats Max/ { m = $3; if ($4 > m) m = $4; if ($5 > m) m = $5 }
             END { printf "mean %.2f%%, max %.2f%%", 100 * a, 100 * m }'
}
echo "exact vs exrenvmap -b: $(relerr "$BENCH_TMP/x.exr" "$BENCH_TMP/e.exr") (goal: mean within 2%)"
echo "sh (order 2) vs exact: $(relerr "$BENCH_TMP/s.exr" "$BENCH_TMP/x.exr")"
echo
measure read oiiotool "$BIG" --printstats
row "oiiotool BIG --printstats (reads every pixel)"; read_s=$SECONDS_MEDIAN
measure shbig "$T" --width 128 "$BIG" -o "$BENCH_TMP/sb.exr"
row "diffuse-convolve --method sh (4096x2048 in)"; sh_s=$SECONDS_MEDIAN
echo "sh on 4096x2048: $(ratio "$sh_s" "$read_s")x the time of reading it (goal <= 1)"
measure exactbig "$T" --method exact --width 64 "$BIG" -o "$BENCH_TMP/xb.exr"
row "diffuse-convolve --method exact --width 64 (4096x2048 in)"; xb_s=$SECONDS_MEDIAN
echo "exact on 4096x2048 to 64x32: $(ratio "$xb_s" "$read_s")x the time of reading it (goal <= 2)"
measure treebig "$T" --method tree --width 64 "$BIG" -o "$BENCH_TMP/tb.exr"
row "diffuse-convolve --method tree --width 64 (4096x2048 in)"; tb_s=$SECONDS_MEDIAN
echo "tree on 4096x2048 to 64x32: $(ratio "$tb_s" "$read_s")x the time of reading it;" \
    "vs exact: $(relerr "$BENCH_TMP/tb.exr" "$BENCH_TMP/xb.exr")"
