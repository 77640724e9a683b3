#!/bin/sh
# cube2latlong and latlong2cube beside exrenvmap and ffmpeg's v360 filter,
# on the same EXR inputs in one run:
#   cube (512^2 faces, 1x6)  -> 1024x512 lat-long
#   2048x1024 lat-long       -> cube with 512^2 faces
# Inputs are made from OpenEXR's Kerner lat-long photograph (shared/) when
# present, else from a synthetic scene; half RGB, zip (as OpenEXR's own
# environment maps and what exrenvmap writes).
#   sh bench/envmap.sh
. "$(dirname "$0")/lib.sh"
need oiiotool exrenvmap
LL="$BENCH_TMP/latlong.exr"
CUBE="$BENCH_TMP/cube.exr"
make_latlong "$LL" 2048 half
"$TEXKIT_BIN/latlong2cube" "$LL" -o "$CUBE" --size 512

echo "environment maps, median of $RUNS; machine: $(machine)"
printf '%-58s %9s %9s\n' "command" "seconds" "peak MiB"
row() { printf '%-58s %9s %9d\n' "$1" "$SECONDS_MEDIAN" "$((KB_MEDIAN / 1024))"; }

measure floor oiiotool "$CUBE" -o "$BENCH_TMP/copy.exr"
row "oiiotool CUBE -o OUT.exr (I/O floor)"
measure exr exrenvmap -ci -l -w 1024 "$CUBE" "$BENCH_TMP/e.exr"
row "exrenvmap -ci -l -w 1024 CUBE OUT.exr"; exr_s=$SECONDS_MEDIAN
ff_s=""
if command -v ffmpeg >/dev/null 2>&1; then
    measure ffmpeg ffmpeg -y -loglevel error -i "$CUBE" \
        -vf v360=input=c1x6:output=e:w=1024:h=512 -frames:v 1 "$BENCH_TMP/f.exr"
    row "ffmpeg -i CUBE -vf v360=c1x6:e:w=1024:h=512 OUT.exr"; ff_s=$SECONDS_MEDIAN
fi
measure c2l "$TEXKIT_BIN/cube2latlong" --width 1024 "$CUBE" -o "$BENCH_TMP/t.exr"
row "cube2latlong --width 1024 CUBE -o OUT.exr"; c2l_s=$SECONDS_MEDIAN
measure c2lk "$TEXKIT_BIN/cube2latlong" --filter lanczos3 --width 1024 "$CUBE" -o "$BENCH_TMP/t.exr"
row "cube2latlong --filter lanczos3 --width 1024 CUBE -o OUT"
echo "cube2latlong: $(ratio "$exr_s" "$c2l_s")x faster than exrenvmap (goal >= 4)"
[ -n "$ff_s" ] && echo "cube2latlong: $(ratio "$ff_s" "$c2l_s")x faster than ffmpeg v360 (goal > 1)"
echo
measure exr2 exrenvmap -li -c -w 512 "$LL" "$BENCH_TMP/ec.exr"
row "exrenvmap -li -c -w 512 LATLONG OUT.exr"; exr2_s=$SECONDS_MEDIAN
if command -v ffmpeg >/dev/null 2>&1; then
    measure ffmpeg2 ffmpeg -y -loglevel error -i "$LL" \
        -vf v360=input=e:output=c1x6:w=512:h=3072 -frames:v 1 "$BENCH_TMP/fc.exr"
    row "ffmpeg -i LATLONG -vf v360=e:c1x6:w=512:h=3072 OUT.exr"
fi
measure l2c "$TEXKIT_BIN/latlong2cube" --size 512 "$LL" -o "$BENCH_TMP/tc.exr"
row "latlong2cube --size 512 LATLONG -o OUT.exr"; l2c_s=$SECONDS_MEDIAN
measure l2ck "$TEXKIT_BIN/latlong2cube" --filter lanczos3 --size 512 "$LL" -o "$BENCH_TMP/tc.exr"
row "latlong2cube --filter lanczos3 --size 512 LATLONG -o OUT"
echo "latlong2cube: $(ratio "$exr2_s" "$l2c_s")x faster than exrenvmap (goal >= 4)"

# What a round trip keeps: the 1024x512 lat-long -> 512^2 cube -> back,
# PSNR on x/(1+x) against it, exrenvmap beside each --filter (goal for the
# sharp filters: at least 1 dB over exrenvmap).
tonemapped_psnr() {
    oiiotool "$1" --ch R,G,B --dup --addc 1 --div "$2" --ch R,G,B --dup --addc 1 --div --diff 2>&1 \
        | sed -n 's/^ *Peak SNR = *//p' | awk '{ printf "%.2f", $1 }'
}
echo
SMALL="$BENCH_TMP/ll1k.exr"
make_latlong "$SMALL" 1024 float
exrenvmap -li -c -w 512 "$SMALL" "$BENCH_TMP/rc.exr" >/dev/null
exrenvmap -ci -l -w 1024 "$BENCH_TMP/rc.exr" "$BENCH_TMP/rb.exr" >/dev/null
echo "round trip, PSNR dB: exrenvmap $(tonemapped_psnr "$SMALL" "$BENCH_TMP/rb.exr")"
for f in area bilinear bicubic lanczos3; do
    "$TEXKIT_BIN/latlong2cube" --filter $f --size 512 "$SMALL" -o "$BENCH_TMP/rc.exr"
    "$TEXKIT_BIN/cube2latlong" --filter $f --width 1024 "$BENCH_TMP/rc.exr" -o "$BENCH_TMP/rb.exr"
    echo "round trip, PSNR dB: --filter $f $(tonemapped_psnr "$SMALL" "$BENCH_TMP/rb.exr")"
done
