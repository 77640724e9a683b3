#!/bin/sh
# texrender against POV-Ray 3.7 on a scene both express: a unit sphere with
# a spherical image map (1024x512 PNG), one distant white light, seen from
# 4 units away with a 35-degree lens, no antialiasing (one ray a pixel).
# Whole-process time, median of RUNS, each writing its quickest 16-bit
# output (POV-Ray a PPM, texrender a half EXR: PNG's compression would cost
# either more than the render), and how far the two images are apart (PSNR
# on linear RGB; POV-Ray samples the map bilinearly, as --filter bilinear
# does; EWA filters the pixel's footprint). Then the same
# ball bump-mapped by a height map (timed only: POV-Ray's bump_size is not
# Blinn's height scale), and POV-Ray's own antialiasing (+A0.1 +AM2 +R3).
#   sh bench/texrender.sh        (SIZE=1024 for the image's side)
. "$(dirname "$0")/lib.sh"
need oiiotool idiff povray
SIZE=${SIZE:-512}
cd "$BENCH_TMP"
oiiotool --pattern checker:width=32:height=32:color1=0.1,0.2,0.6:color2=0.9,0.8,0.3 1024x512 3 \
    --pattern fill:topleft=1,0.3,0.3:topright=0.3,1,0.3:bottomleft=0.3,0.3,1:bottomright=1,1,1 \
    1024x512 3 --mul -d uint8 -o tex.png
oiiotool --pattern noise:type=gaussian:mean=0.5:stddev=0.2:seed=3 64x32 1 --resize 1024x512 \
    -d uint8 -o height.png
# POV-Ray is left-handed (+z into the screen): its camera at z = -4 is
# texrender's at z = +4; its spherical map turned -90 degrees about y puts
# the image's centre where texrender's s = 1/2 is (facing the camera).
pov() {  # FILE NORMAL
    cat >"$1" <<EOF
#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { perspective location <0, 0, -4> look_at <0, 0, 0> right x up y angle 35 }
light_source { <1, 2, -3> color rgb 1 parallel point_at <0, 0, 0> }
sphere { <0, 0, 0>, 1
  texture { pigment { image_map { png "tex.png" map_type 1 interpolate 2 } }
            $2
            finish { ambient 0 emission 0 diffuse 1 specular 0 } rotate y*270 } }
EOF
}
pov ball.pov ""
pov bumps.pov 'normal { bump_map { png "height.png" map_type 1 interpolate 2 bump_size 2 } }'
POV="povray +W$SIZE +H$SIZE -D -V +FP16 -GA"
TR="$TEXKIT_BIN/texrender tex.png --camera 0,0,4,0,0,0,35 --light 1,2,3 --size ${SIZE}x$SIZE -d half"
psnr() { idiff -a "$1" "$2" 2>&1 | sed -n 's/^ *Peak SNR = *//p'; }

echo "texrender vs POV-Ray 3.7: textured sphere, ${SIZE}x$SIZE, one ray a pixel, median of $RUNS"
echo "machine: $(machine)"
printf '%-44s %9s %12s\n' "" "seconds" "PSNR dB"
# shellcheck disable=SC2086
measure povray $POV -Iball.pov +Opov.ppm -A
oiiotool pov.ppm --ch R,G,B --colorconvert sRGB linear -d float -o g-pov.exr
pov_s=$SECONDS_MEDIAN
printf '%-44s %9s %12s\n' "povray (image_map, interpolate 2)" "$pov_s" "(ref)"
for f in bilinear ewa; do
    # shellcheck disable=SC2086
    measure "$f" $TR --filter $f -o "tr-$f.exr"
    oiiotool "tr-$f.exr" --ch R,G,B -d float -o "g-$f.exr"
    printf '%-44s %9s %12s\n' "texrender --filter $f" "$SECONDS_MEDIAN" \
        "$(psnr "g-$f.exr" g-pov.exr)"
    eval "tr_${f}_s=$SECONDS_MEDIAN"
done
# shellcheck disable=SC2086
measure povray-bumps $POV -Ibumps.pov +Obumps.ppm -A
pov_bump_s=$SECONDS_MEDIAN
printf '%-44s %9s\n' "povray with bump_map" "$pov_bump_s"
# shellcheck disable=SC2086
measure bumps $TR --filter ewa --bump height.png --bump-scale 0.01 -o tr-bumps.exr
tr_bump_s=$SECONDS_MEDIAN
printf '%-44s %9s\n' "texrender --filter ewa --bump" "$tr_bump_s"
# shellcheck disable=SC2086
measure povray-aa $POV -Iball.pov +Opov-aa.ppm +A0.1 +AM2 +R3
printf '%-44s %9s\n' "povray +A0.1 +AM2 +R3 (antialiased)" "$SECONDS_MEDIAN"
echo "texrender bilinear is $(ratio "$pov_s" "$tr_bilinear_s")x, ewa $(ratio "$pov_s" "$tr_ewa_s")x" \
    "POV-Ray's speed, with bumps $(ratio "$pov_bump_s" "$tr_bump_s")x (goal: faster than POV-Ray, > 1)"
