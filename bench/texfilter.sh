#!/bin/sh
# texfilter on the horizon scene against ImageMagick's EWA distort: a tiled
# 512x512 checkerboard of 32-texel squares whose far edge is squeezed toward
# the horizon (y = 64 of a 256x256 output), every filter's PSNR against
# texfilter's exact area-weighted reference, whole-process time, and texel
# (or table) reads per pixel.
#   sh bench/texfilter.sh        (IM_RUNS=3 to time ImageMagick 3 times)
. "$(dirname "$0")/lib.sh"
need oiiotool idiff convert
IM_RUNS=${IM_RUNS:-1}
CHECKER="$BENCH_TMP/checker.png"
oiiotool --pattern checker:width=32:height=32:color1=0,0,0:color2=1,1,1 512x512 3 -d uint8 \
    -o "$CHECKER"
QUAD=104,100,152,100,0,256,256,256
IM_POINTS='0,0 104,100  512,0 152,100  0,512 0,256  512,512 256,256'
# ImageMagick filters the 8-bit values as they are; so does texfilter with
# --colorspace linear (no sRGB decoding), into a float EXR.
set -- "$TEXKIT_BIN/texfilter" "$CHECKER" --colorspace linear --quad $QUAD --wrap periodic \
    --size 256x256  # then: --filter NAME -o OUT
grey() { oiiotool "$1" --ch 0 -d float -o "$2"; }  # the first channel, as float
psnr() { idiff -a "$1" "$2" 2>&1 | sed -n 's/^ *Peak SNR = *//p'; }

echo "texfilter vs ImageMagick EWA: horizon scene, 512^2 checker -> 256x256, median of $RUNS"
echo "machine: $(machine)"
measure exact "$@" --filter exact -o "$BENCH_TMP/exact.exr"
exact_s=$SECONDS_MEDIAN
grey "$BENCH_TMP/exact.exr" "$BENCH_TMP/ref.exr"
printf '%-34s %9s %9s %12s\n' "filter" "PSNR dB" "seconds" "reads/pixel"
for f in point bilinear box mip-nearest trilinear sat aniso ewa; do
    measure "$f" "$@" --filter "$f" -o "$BENCH_TMP/$f.exr"
    grey "$BENCH_TMP/$f.exr" "$BENCH_TMP/g.exr"
    p=$(psnr "$BENCH_TMP/g.exr" "$BENCH_TMP/ref.exr")
    reads=$("$@" --filter "$f" -o "$BENCH_TMP/s.exr" --stats --reference point 2>&1 \
        | sed -n "s/^texfilter: $f: .*, \([0-9.]*\) reads\/pixel/\1/p")
    printf '%-34s %9.2f %9s %12s\n' "texfilter --filter $f" "$p" "$SECONDS_MEDIAN" "$reads"
    [ "$f" = ewa ] && { ewa_s=$SECONDS_MEDIAN; ewa_p=$p; }
done
printf '%-34s %9s %9s\n' "texfilter --filter exact" "(ref)" "$exact_s"
RUNS=$IM_RUNS measure magick convert "$CHECKER" -virtual-pixel tile -mattecolor black \
    -define distort:viewport=256x256+0+0 -distort Perspective "$IM_POINTS" "$BENCH_TMP/im.png"
im_s=$SECONDS_MEDIAN
grey "$BENCH_TMP/im.png" "$BENCH_TMP/g.exr"
im_p=$(psnr "$BENCH_TMP/g.exr" "$BENCH_TMP/ref.exr")
printf '%-34s %9.2f %9s %12s\n' "convert -distort Perspective (EWA)" "$im_p" "$im_s" "-"
# The same texels as a float EXR (read by OpenEXR, as the PNG is by libpng).
oiiotool "$CHECKER" -d float -o "$BENCH_TMP/checker.exr"
measure ewa-exr "$TEXKIT_BIN/texfilter" "$BENCH_TMP/checker.exr" --quad $QUAD --wrap periodic \
    --size 256x256 --filter ewa -o "$BENCH_TMP/ewa2.exr"
printf '%-34s %9s %9s\n' "texfilter --filter ewa, EXR input" "" "$SECONDS_MEDIAN"
echo "texfilter ewa from the EXR is $(ratio "$im_s" "$SECONDS_MEDIAN")x faster than ImageMagick"
echo "texfilter ewa is $(ratio "$im_s" "$ewa_s")x faster than ImageMagick (goal >= 100)," \
    "PSNR $(awk -v a="$ewa_p" -v b="$im_p" 'BEGIN { printf "%+.2f", a - b }') dB against it" \
    "(goal >= -0.5)"
