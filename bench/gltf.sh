#!/bin/sh
# gltf2ktx2 on a material set of five 2048x2048 maps (base colour, normal,
# metallic-roughness, emissive, occlusion) in a BoxTextured-shaped glTF:
# time per asset and per megatexel, and the GLB's size beside the PNGs'.
# The peer that does this job, gltf-transform uastc, needs KTX-Software's
# ktx, which Debian does not ship: beside it here are the same five maps
# through mkmip one by one (the work without the glTF) and a plain
# oiiotool copy of each PNG (the I/O floor).
#   sh bench/gltf.sh            (RUNS=5 for steadier medians)
. "$(dirname "$0")/lib.sh"
need oiiotool node
T=$BENCH_TMP
G="$TEXKIT_BIN/gltf2ktx2"
M="$TEXKIT_BIN/mkmip"
[ -d "$ROOT/tests/node/node_modules" ] || { echo "bench: tests/node has no node_modules (sh scripts/install-deps.sh)" >&2; exit 1; }

# The maps, from Blender's forest HDRI: tone-mapped x/(1+x) to sRGB as the
# base colour, its luminance's normal map, metallic-roughness and occlusion
# from its channels, the bright sky as emissive.
FOREST=$(data_file blender-data /usr/share/blender/datafiles/studiolights/world/forest.exr)
oiiotool "$FOREST" --ch R,G,B --resize 2048x2048 --dup --addc 1 --div -o "$T/tone.exr"
oiiotool "$T/tone.exr" --tocolorspace sRGB -d uint8 -o "$T/base.png"
oiiotool "$T/tone.exr" --chsum:weight=0.2126,0.7152,0.0722 -d uint8 -o "$T/height.png"
"$TEXKIT_BIN/bump2normal" "$T/height.png" --scale 4 -d uint8 -o "$T/normal.png"
oiiotool "$T/tone.exr" --ch 0,G,B -d uint8 -o "$T/mr.png"
oiiotool "$T/tone.exr" --ch R,R,R -d uint8 -o "$T/occlusion.png"
oiiotool "$T/tone.exr" --subc 0.6 --clamp:min=0 --mulc 2.5 --tocolorspace sRGB -d uint8 -o "$T/emissive.png"
node "$ROOT/tests/node/gltf-box.mjs" "$T/box.gltf" "$T/base.png" "$T/normal.png" "$T/mr.png" \
    "$T/emissive.png" "$T/occlusion.png"
MAPS="base normal mr emissive occlusion"
png=0
for m in $MAPS; do png=$((png + $(wc -c <"$T/$m.png"))); done

echo "gltf2ktx2: five 2048x2048 maps (21.0 megatexels at level 0), $(machine)"
measure copy sh -c "for m in $MAPS; do oiiotool '$T/'\$m.png -o '$T/'\$m-copy.png; done"
copy=$SECONDS_MEDIAN
printf '%-40s %7.2f s\n' "oiiotool copy of each PNG (I/O floor)" "$copy"
measure mkmip sh -c "
    '$M' '$T/base.png' --gpu-format uastc-srgb --zstd -o '$T/m0.ktx2' &&
    '$M' '$T/normal.png' --normal-map --gpu-format uastc-normal --zstd -o '$T/m1.ktx2' &&
    '$M' '$T/mr.png' --gpu-format uastc --zstd -o '$T/m2.ktx2' &&
    '$M' '$T/emissive.png' --gpu-format uastc-srgb --zstd -o '$T/m3.ktx2' &&
    '$M' '$T/occlusion.png' --gpu-format uastc --zstd -o '$T/m4.ktx2'"
mk=$SECONDS_MEDIAN
printf '%-40s %7.2f s\n' "mkmip, the five maps one by one" "$mk"
for q in fast normal best; do
    measure "gltf2ktx2 $q" "$G" "$T/box.gltf" --quality $q -o "$T/box-$q.glb"
    printf '%-40s %7.2f s  %5.3f s/megatexel  %4.0f MB peak  GLB %d bytes (PNGs %d: %s)\n' \
        "gltf2ktx2 --quality $q" "$SECONDS_MEDIAN" \
        "$(awk -v s="$SECONDS_MEDIAN" 'BEGIN { print s / 20.97 }')" "$((KB_MEDIAN / 1024))" \
        "$(wc -c <"$T/box-$q.glb")" "$png" \
        "$(ratio "$(wc -c <"$T/box-$q.glb")" "$png")x"
    [ $q = normal ] && normal=$SECONDS_MEDIAN
done
measure "no fallback" "$G" "$T/box.gltf" --no-fallback -o "$T/web.glb"
printf '%-40s %7.2f s  GLB %d bytes (%sx the PNGs)\n' "gltf2ktx2 --no-fallback" "$SECONDS_MEDIAN" \
    "$(wc -c <"$T/web.glb")" "$(ratio "$(wc -c <"$T/web.glb")" "$png")"
echo "gltf2ktx2 normal / mkmip one by one: $(ratio "$normal" "$mk") (the same encoding: 1.00 is no glTF cost)"
