#!/bin/sh
# GPU block compression side by side, on real files: texkit's mkmip against
# nvcompress (nvtt 2.0.8, -nocuda) for BC1/BC3/BC5 and against astcenc for
# BC7, BC6H and ASTC; PSNR of each file's level 0 as OpenImageIO (DDS) or astcenc
# (ASTC) decodes it, against the source texels.
#   sh bench/gpu.sh            (RUNS=5 for steadier medians)
# Inputs: OpenEXR's Kerner photo (../shared) as an 8-bit sRGB 2048x1024,
# colobot's game textures and a face of Blender's "sunset" studio HDRI
# (Debian's colobot-common-textures and blender-data, unpacked here with
# apt-get download when not installed).
. "$(dirname "$0")/lib.sh"
need nvcompress astcenc oiiotool
M="$TEXKIT_BIN/mkmip"
T=$BENCH_TMP

KERNER="$ROOT/../shared/data/openexr-images/KernerEnvLatLong.exr"
[ -f "$KERNER" ] || { echo "bench: $KERNER missing" >&2; exit 1; }
oiiotool "$KERNER" --ch R,G,B --resize 2048x1024 --tocolorspace sRGB -d uint8 -o "$T/photo.png"
cp "$(data_file colobot-common-textures /usr/share/games/colobot/textures/back01.png)" "$T/backdrop.png"
cp "$(data_file colobot-common-textures /usr/share/games/colobot/textures/interface/intro1.png)" "$T/intro.png"
SUNSET=$(data_file blender-data /usr/share/blender/datafiles/studiolights/world/sunset.exr)
"$TEXKIT_BIN/latlong2cube" "$SUNSET" --size 512 -o "$T/sun_%.exr"
oiiotool "$T/sun_+Z.exr" --ch R,G,B --clamp:min=0:max=1 --tocolorspace sRGB -d uint8 -o "$T/sky.png"
# A normal map from the photo's luminance, for BC5.
oiiotool "$T/photo.png" --chsum:weight=0.2126,0.7152,0.0722 -d uint8 -o "$T/height.png"
"$TEXKIT_BIN/bump2normal" "$T/height.png" --scale 4 -o "$T/normal.png"

# psnr SOURCE DECODED CHANNELS: OpenImageIO's PSNR over those channels
# (alpha as stored: a TIFF's alpha under 255, as in a BC7 transcode of an
# opaque UASTC, is not premultiplied into the colour on reading).
psnr() {
    oiiotool --iconfig oiio:UnassociatedAlpha 1 -i:ch="$3" "$1" \
        --iconfig oiio:UnassociatedAlpha 1 -i:ch="$3" "$2" --diff 2>&1 | sed -n 's/^ *Peak SNR = *//p' | awk '{ printf "%.2f", $1 }'
}
# level0 DDS EXR: the DDS's level 0 as OpenImageIO decodes it (an EXR keeps
# the channels' names and values; a PNG would take two channels as grey
# and alpha).
level0() { oiiotool "$1" --selectmip 0 -o "$2" >/dev/null 2>&1; }

echo "GPU block compression, median of $RUNS; machine: $(machine)"
echo "texkit: mkmip --gpu-format F --colorspace linear (code values as they are, as the peers take them)"
printf '%-9s %-10s %26s %26s %8s %8s\n' format input "texkit s / dB" "peer s / dB" speed "dB diff"
row() { # FORMAT INPUT TK_S TK_DB PEER PEER_S PEER_DB
    printf '%-9s %-10s %12s / %-11s %12s / %-11s %7sx %+8.2f  (%s)\n' "$1" "$2" "$3" "$4" "$6" "$7" \
        "$(ratio "$6" "$3")" "$(awk -v a="$4" -v b="$7" 'BEGIN { print a - b }')" "$5"
}

# BC1, BC3, BC5 against nvcompress, both making the whole MIP chain.
for job in "bc1 photo R,G,B" "bc1 sky R,G,B" "bc1 backdrop R,G,B" "bc3 intro R,G,B,A" "bc5 normal R,G"; do
    set -- $job
    f=$1 in=$2 ch=$3
    measure "mkmip $f" "$M" "$T/$in.png" --colorspace linear --gpu-format "$f" -o "$T/tk.dds"
    tk_s=$SECONDS_MEDIAN
    level0 "$T/tk.dds" "$T/tk.exr"
    tk_db=$(psnr "$T/$in.png" "$T/tk.exr" "$ch")
    measure "nvcompress $f" nvcompress -"$f" -nocuda "$T/$in.png" "$T/nv.dds"
    nv_s=$SECONDS_MEDIAN
    level0 "$T/nv.dds" "$T/nv.exr"
    nv_db=$(psnr "$T/$in.png" "$T/nv.exr" "$ch")
    row "$f" "$in" "$tk_s" "$tk_db" "nvcompress -$f -nocuda, MIP chains" "$nv_s" "$nv_db"
    eval "goal_${f}_$in='$(ratio "$nv_s" "$tk_s")x the speed, $(awk -v a="$tk_db" -v b="$nv_db" 'BEGIN { printf "%+.2f", a - b }') dB'"
done

# BC7 against ASTC 4x4 (the same 8 bits a texel) at astcenc -medium;
# both level 0 alone (mkmip --nomipmap).
for in in photo sky backdrop; do
    measure "mkmip bc7" "$M" "$T/$in.png" --colorspace linear --gpu-format bc7 --nomipmap -o "$T/tk.dds"
    tk_s=$SECONDS_MEDIAN
    level0 "$T/tk.dds" "$T/tk.exr"
    tk_db=$(psnr "$T/$in.png" "$T/tk.exr" R,G,B)
    measure "astcenc 4x4" astcenc -cl "$T/$in.png" "$T/a.astc" 4x4 -medium -silent
    a_s=$SECONDS_MEDIAN
    astcenc -dl "$T/a.astc" "$T/a.png" -silent >/dev/null
    a_db=$(psnr "$T/$in.png" "$T/a.png" R,G,B)
    row bc7 "$in" "$tk_s" "$tk_db" "astcenc -cl 4x4 -medium" "$a_s" "$a_db"
done

# BC7 --quality best (all eight modes) beside normal, level 0 alone, on the
# backdrop, the photo and an alpha-heavy foliage texture (UFO:AI's chestnut
# leaves, Debian's ufoai-data; RGB and alpha PSNR against mkmip's own
# uncompressed rgba8 texels, which hold the PNG's colour under clear
# texels as mkmip stores it). The encoders outside Debian, measured once
# on this machine kind (#35): Basis Universal's bc7e level 4 on the
# backdrop 50.03 dB in 2.94 s (one thread), bc7enc_rdo 49.31 dB in 0.62 s.
LEAVES_PK3=$(data_file ufoai-data /usr/share/games/ufoai/base/0models.pk3)
python3 -c 'import sys, zipfile; open(sys.argv[3], "wb").write(zipfile.ZipFile(sys.argv[1]).read(sys.argv[2]))' \
    "$LEAVES_PK3" models/objects/vegi/chestnut/leaves1.png "$T/leaves.png"
"$M" "$T/leaves.png" --colorspace linear --gpu-format rgba8 --nomipmap -o "$T/leaves_rgba8.dds"
level0 "$T/leaves_rgba8.dds" "$T/leaves_ref.exr"
echo
printf '%-9s %-13s %26s %26s %8s %8s\n' "bc7 best" input "normal s / dB" "best s / dB" time "dB gain"
for job in "backdrop $T/backdrop.png R,G,B" "photo $T/photo.png R,G,B" \
    "leaves-rgb $T/leaves_ref.exr R,G,B" "leaves-alpha $T/leaves_ref.exr A"; do
    set -- $job
    in=$1 ref=$2 ch=$3
    src=$T/${in%%-*}.png
    for q in normal best; do
        measure "mkmip bc7 $q" "$M" "$src" --colorspace linear --gpu-format bc7 --quality "$q" \
            --nomipmap -o "$T/tk.dds"
        eval "${q}_s=\$SECONDS_MEDIAN"
        level0 "$T/tk.dds" "$T/tk.exr"
        eval "${q}_db=\$(psnr \"\$ref\" \"\$T/tk.exr\" \"\$ch\")"
    done
    printf '%-9s %-13s %12s / %-11s %12s / %-11s %7sx %+8.2f\n' bc7 "$in" "$normal_s" "$normal_db" \
        "$best_s" "$best_db" "$(ratio "$best_s" "$normal_s")" \
        "$(awk -v a="$best_db" -v b="$normal_db" 'BEGIN { print a - b }')"
done
echo "bc7 best on the backdrop: goal >= 50.03 dB (bc7e level 4) in < 2.94 s"
echo

# UASTC (Basis Universal's transcodable 4x4, --gpu-format uastc) normal and
# best, level 0 alone, beside astcenc's ASTC 4x4 -medium (the format UASTC
# transcodes to without loss; the Debian peer nearest), on the backdrop and
# Blender's forest HDRI tone-mapped (x/(1+x), sRGB) to an 8-bit 2048x1024,
# as #34 measured the encoders outside Debian: ktx create --encode uastc
# 1.26 / 0.75 s at 45.21 / 47.62 dB, basisu -uastc level 2 4.22 / 2.27 s
# at 45.45 / 48.02 dB (forest / backdrop). PSNR of texkit's own decoding,
# which equals Basis Universal's RGBA32 transcode (tests/cli/gpu.sh).
oiiotool "$(data_file blender-data /usr/share/blender/datafiles/studiolights/world/forest.exr)" \
    --ch R,G,B --resize 2048x1024 --dup --addc 1 --div --tocolorspace sRGB -d uint8 -o "$T/forest8.png"
for in in forest8 backdrop; do
    for q in normal best; do
        measure "mkmip uastc $q" "$M" "$T/$in.png" --colorspace linear --gpu-format uastc \
            --quality "$q" --nomipmap -o "$T/tk.ktx2"
        tk_s=$SECONDS_MEDIAN
        "$M" "$T/tk.ktx2" --nomipmap --colorspace linear -d uint8 -o "$T/tk.tif" >/dev/null 2>&1
        tk_db=$(psnr "$T/$in.png" "$T/tk.tif" R,G,B)
        measure "astcenc 4x4" astcenc -cl "$T/$in.png" "$T/a.astc" 4x4 -medium -silent
        a_s=$SECONDS_MEDIAN
        astcenc -dl "$T/a.astc" "$T/a.png" -silent >/dev/null
        a_db=$(psnr "$T/$in.png" "$T/a.png" R,G,B)
        row "uastc $q" "$in" "$tk_s" "$tk_db" "astcenc -cl 4x4 -medium" "$a_s" "$a_db"
        # What a desktop GPU gets: Basis Universal's transcode to BC7 (the
        # transcoder three.js ships, in node), beside the UASTC texels.
        if [ -d "$ROOT/tests/node/node_modules/three" ]; then
            node "$ROOT/tests/node/uastc-transcode.mjs" "$T/tk.ktx2" "$T/tx" >/dev/null
            "$M" "$T/tx-bc7.ktx2" --nomipmap --colorspace linear -d uint8 -o "$T/tx.tif" >/dev/null 2>&1
            bc7_db=$(psnr "$T/$in.png" "$T/tx.tif" R,G,B)
            printf '%-9s %-10s BC7 transcode %s dB, %s dB under the UASTC texels (goal: 0.5)\n' \
                "uastc $q" "$in" "$bc7_db" "$(awk -v a="$tk_db" -v b="$bc7_db" 'BEGIN { printf "%.2f", a - b }')"
        fi
    done
done
echo "uastc normal goal: >= basisu level 2 (45.45 / 48.02 dB) in < ktx create's 1.26 / 0.75 s;"
echo "uastc best goal: >= basisu level 3 (45.68 dB on the forest)"
echo

# UASTC --rdo (rate-distortion for zstd): the zstd-18 KTX2's size and the
# PSNR of its UASTC texels at four lambdas, beside the file without, level
# 0 alone. No peer in Debian; Basis Universal 2.50's basisu -uastc (level
# 2) -uastc_rdo_l, built from source and measured on this machine kind
# (its blocks' zstd-18 size): back01 0.5 / 1 / 2 27.5 / 34.0 / 38.1%
# smaller at 2.91 / 4.60 / 6.48 dB less (7.0-7.5 s), the forest 14.0 /
# 21.8 / 28.8% at 2.86 / 5.42 / 7.91 dB less (10.4-11.7 s).
for in in backdrop forest8; do
    measure "mkmip uastc" "$M" "$T/$in.png" --colorspace linear --gpu-format uastc \
        --nomipmap --zstd -o "$T/rdo0.ktx2"
    base_s=$SECONDS_MEDIAN base_b=$(wc -c <"$T/rdo0.ktx2")
    "$M" "$T/rdo0.ktx2" --nomipmap --colorspace linear -d uint8 -o "$T/rdo.tif" >/dev/null 2>&1
    base_db=$(psnr "$T/$in.png" "$T/rdo.tif" R,G,B)
    printf '%-9s %-10s no RDO %9s bytes %s dB in %s s\n' "uastc" "$in" "$base_b" "$base_db" "$base_s"
    for l in 0.5 1 2 4; do
        measure "mkmip uastc --rdo=$l" "$M" "$T/$in.png" --colorspace linear --gpu-format uastc \
            --nomipmap --zstd --rdo="$l" -o "$T/rdo.ktx2"
        s=$SECONDS_MEDIAN b=$(wc -c <"$T/rdo.ktx2")
        "$M" "$T/rdo.ktx2" --nomipmap --colorspace linear -d uint8 -o "$T/rdo.tif" >/dev/null 2>&1
        db=$(psnr "$T/$in.png" "$T/rdo.tif" R,G,B)
        printf '%-9s %-10s --rdo=%-4s %9s bytes %s dB in %s s: %s%% smaller, %s dB less\n' "uastc" "$in" \
            "$l" "$b" "$db" "$s" "$(awk -v a="$b" -v z="$base_b" 'BEGIN { printf "%.1f", 100 * (1 - a / z) }')" \
            "$(awk -v a="$db" -v z="$base_db" 'BEGIN { printf "%.2f", z - a }')"
    done
done
echo "uastc --rdo goal (#34): the default 30% smaller at <= 1.5 dB less"
echo

# BC6H against ASTC 4x4 HDR (astcenc -ch -medium), level 0 alone, on two
# of Blender's HDRIs as float EXR (uncompressed: astcenc's EXR reader takes
# no ZIP); PSNR on x/(1+x), texel by texel.
tonemapped_psnr() {
    oiiotool "$1" --ch R,G,B --dup --addc 1 --div "$2" --ch R,G,B --dup --addc 1 --div --diff 2>&1 \
        | sed -n 's/^ *Peak SNR = *//p' | awk '{ printf "%.2f", $1 }'
}
for hdri in sunset forest; do
    oiiotool "$(data_file blender-data /usr/share/blender/datafiles/studiolights/world/$hdri.exr)" \
        --ch R,G,B -d float --compression none -o "$T/$hdri.exr"
    measure "mkmip bc6h" "$M" "$T/$hdri.exr" --gpu-format bc6h --nomipmap -o "$T/tk.dds"
    tk_s=$SECONDS_MEDIAN
    level0 "$T/tk.dds" "$T/tk.exr"
    tk_db=$(tonemapped_psnr "$T/$hdri.exr" "$T/tk.exr")
    measure "astcenc hdr" astcenc -ch "$T/$hdri.exr" "$T/a.astc" 4x4 -medium -silent
    a_s=$SECONDS_MEDIAN
    astcenc -dh "$T/a.astc" "$T/a.exr" -silent >/dev/null
    a_db=$(tonemapped_psnr "$T/$hdri.exr" "$T/a.exr")
    row bc6h "$hdri" "$tk_s" "$tk_db" "astcenc -ch 4x4 -medium, x/(1+x)" "$a_s" "$a_db"
done

# ASTC 6x6 through libastcenc against the astcenc command: the same blocks.
measure "mkmip astc" "$M" "$T/photo.png" --colorspace linear --gpu-format astc-6x6 --nomipmap -o "$T/tk.ktx2"
tk_s=$SECONDS_MEDIAN
measure "astcenc 6x6" astcenc -cl "$T/photo.png" "$T/a.astc" 6x6 -medium -silent
a_s=$SECONDS_MEDIAN
node "$ROOT/tests/node/ktx2-info.mjs" "$T/tk.ktx2" 0 0 "$T/tk.blocks" >/dev/null
tail -c +17 "$T/a.astc" >"$T/a.blocks"
same=$(cmp -s "$T/tk.blocks" "$T/a.blocks" && echo "same blocks" || echo "DIFFERENT blocks")
printf '%-9s %-10s %12s s %28s s   %s\n' astc-6x6 photo "$tk_s" "$a_s (astcenc -cl 6x6 -medium)" "$same"

# The MIP chain's cost against level 0 alone.
measure "bc7 chain" "$M" "$T/photo.png" --colorspace linear --gpu-format bc7 -o "$T/chain.dds"
chain_s=$SECONDS_MEDIAN
measure "bc7 level 0" "$M" "$T/photo.png" --colorspace linear --gpu-format bc7 --nomipmap -o "$T/l0.dds"
l0_s=$SECONDS_MEDIAN
echo
echo "BC7 MIP chain ${chain_s} s, level 0 alone ${l0_s} s: $(ratio "$chain_s" "$l0_s")x (goal <= 1.5)"
echo "bc1 photo: ${goal_bc1_photo} nvcompress's (goal >= 2x, >= +0 dB)"
echo "bc1 sky: ${goal_bc1_sky} (goal >= 2x, >= +0 dB); bc3 intro: ${goal_bc3_intro}; bc5 normal: ${goal_bc5_normal}"
echo "astc-6x6 through libastcenc: $same as the astcenc command"
