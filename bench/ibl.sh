#!/bin/sh
# The GGX prefiltered chain beside Filament's cmgen --ibl-ld, in one run,
# on Blender's "forest" studio HDRI (CC0; Debian's blender-data, unpacked
# here with apt-get download when not installed), 1024x512 as it is and
# upsampled to 4096x2048; both stop at 16^2 faces (texkit --min-size 16).
# Then texkit's cost growth over face sizes, and its accuracy against the
# texel-by-texel integral (--method exact) at 64^2.
#   sh bench/ibl.sh            (RUNS=5 for steadier medians)
. "$(dirname "$0")/lib.sh"
need cmgen oiiotool
T="$TEXKIT_BIN/diffuse-convolve"
D=$BENCH_TMP
FOREST=/usr/share/blender/datafiles/studiolights/world/forest.exr
if [ ! -f "$FOREST" ]; then
    (cd "$D" && apt-get download blender-data >/dev/null 2>&1) \
        || { echo "bench: cannot get blender-data (apt-get download)" >&2; exit 1; }
    dpkg-deb -x "$D"/blender-data_*.deb "$D/pkg"
    FOREST="$D/pkg$FOREST"
fi
# cmgen's EXR reader takes no compression: both read the same raw files.
oiiotool "$FOREST" --ch R,G,B -d float --compression none -o "$D/in1k.exr"
oiiotool "$FOREST" --ch R,G,B --resize 4096x2048 -d float --compression none -o "$D/in4k.exr"

# texkit at its default levels (roughness k/(n-1)) and at cmgen's own
# (--roughness-mapping filament: level 1 narrower, the like-for-like job).
echo "GGX prefiltered chains, median of $RUNS; machine: $(machine)"
printf '%-10s %5s %12s %12s %10s %8s %8s\n' input face "linear s" "filament s" "cmgen s" \
    "linear" "filament"
for input in in1k in4k; do
    for size in 256 512; do
        measure texkit "$T" --mips --layout vstrip --size "$size" --min-size 16 \
            "$D/$input.exr" -o "$D/tk.exr"
        tk_s=$SECONDS_MEDIAN
        measure texkit "$T" --mips --layout vstrip --size "$size" --min-size 16 \
            --roughness-mapping filament "$D/$input.exr" -o "$D/tk.exr"
        tf_s=$SECONDS_MEDIAN
        mkdir -p "$D/cm"
        measure cmgen cmgen --quiet --size="$size" --ibl-ld="$D/cm" "$D/$input.exr"
        cm_s=$SECONDS_MEDIAN
        printf '%-10s %5s %12s %12s %10s %7sx %7sx\n' "$input" "$size" "$tk_s" "$tf_s" "$cm_s" \
            "$(ratio "$cm_s" "$tk_s")" "$(ratio "$cm_s" "$tf_s")"
        eval "goal_${input}_$size=$(ratio "$cm_s" "$tf_s")"
    done
done

echo
echo "texkit's cost growth (--mips --min-size 16; seconds):"
printf '%-10s %8s %8s %8s %8s\n' input 64 128 256 512
for input in in1k in4k; do
    line=$(printf '%-10s' "$input")
    for size in 64 128 256 512; do
        measure texkit "$T" --mips --layout vstrip --size "$size" --min-size 16 \
            "$D/$input.exr" -o "$D/tk.exr"
        line="$line $(printf '%8s' "$SECONDS_MEDIAN")"
    done
    echo "$line"
done

# Every level against the texel-by-texel integral of the same input.
echo
"$T" --mips --layout vstrip --size 64 "$D/in1k.exr" -o "$D/tree.exr"
"$T" --mips --layout vstrip --size 64 --method exact "$D/in1k.exr" -o "$D/exact.exr"
worst=0
for level in 1 2 3 4 5 6; do
    e=$(oiiotool "$D/exact.exr" --selectmip $level "$D/tree.exr" --selectmip $level --sub --abs \
        "$D/exact.exr" --selectmip $level --div --printstats 2>&1 |
        awk '/Stats Avg/ { a = ($3 + $4 + $5) / 3 } /Stats Max/ { m = $3; if ($4 > m) m = $4; if ($5 > m) m = $5 }
             END { printf "%.4f %.4f", 100 * a, 100 * m }')
    echo "level $level (roughness $(awk -v k=$level 'BEGIN { print k / 6 }')): mean $(echo "$e" | cut -d' ' -f1)%, max $(echo "$e" | cut -d' ' -f2)% off --method exact"
    worst=$(echo "$e" | awk -v w="$worst" '{ print ($1 > w ? $1 : w) }')
done
echo "GGX accuracy: worst level's mean $worst% off the exact integral (goal <= 0.5%)"
echo "GGX chain at cmgen's levels: ${goal_in1k_256}x cmgen's speed at 256 (1K in), ${goal_in1k_512}x at 512, ${goal_in4k_256}x / ${goal_in4k_512}x from 4K (goal >= 2)"

# The DFG lookup table beside cmgen --ibl-dfg (1024 Hammersley samples a
# texel, half floats); texkit's table is a noise-free quadrature.
echo
printf '%-24s %5s %10s %10s %8s %12s %12s\n' "DFG table" size "texkit s" "cmgen s" speed "mean diff" "max diff"
for m in "" -multiscatter; do
    for size in 128 256; do
        measure texkit "$T" --dfg "filament$m" --size "$size" -o "$D/dfg_tk.exr"
        tk_s=$SECONDS_MEDIAN
        measure cmgen cmgen --quiet --size="$size" --ibl-dfg="$D/dfg_cm.exr" ${m:+--ibl-dfg$m}
        cm_s=$SECONDS_MEDIAN
        oiiotool "$D/dfg_cm.exr" --ch R,G -d float -o "$D/dfg_cm_rg.exr"
        d=$(oiiotool "$D/dfg_tk.exr" "$D/dfg_cm_rg.exr" --diff 2>&1 |
            awk '/Mean error/ { a = $4 } /Max error/ { m = $4 } END { printf "%.5f %.5f", a, m }')
        printf '%-24s %5s %10s %10s %7sx %12s %12s\n' "filament$m" "$size" "$tk_s" "$cm_s" \
            "$(ratio "$cm_s" "$tk_s")" "$(echo "$d" | cut -d' ' -f1)" "$(echo "$d" | cut -d' ' -f2)"
    done
done

# One command for the whole set: texkit --bundle beside cmgen --deploy
# (skybox, specular chain, SH; texkit also the irradiance cube and DFG),
# at cmgen's levels without texkit's glTF light (like for like), and the
# whole bundle at the default (linear) levels with its glTF light.
echo
printf '%-10s %5s %14s %14s %8s %16s\n' "bundle" face "texkit s" "cmgen s" speed "with glTF s"
for input in in1k in4k; do
    rm -rf "$D/tk_bundle" "$D/cm_deploy"
    measure texkit "$T" --bundle "$D/tk_bundle" --size 256 --roughness-mapping filament \
        --no-gltf "$D/$input.exr"
    tk_s=$SECONDS_MEDIAN
    measure cmgen cmgen --quiet --size=256 --deploy="$D/cm_deploy" "$D/$input.exr"
    cm_s=$SECONDS_MEDIAN
    rm -rf "$D/tk_bundle"
    measure gltf "$T" --bundle "$D/tk_bundle" --size 256 "$D/$input.exr"
    printf '%-10s %5s %14s %14s %7sx %16s\n' "$input" 256 "$tk_s" "$cm_s" "$(ratio "$cm_s" "$tk_s")" \
        "$SECONDS_MEDIAN"
done

# Filament's own files: texkit --bundle-for filament beside cmgen
# --format=ktx --deploy (KTX 1 skybox and chain with the SH in its "sh"
# key, and sh.txt), both at cmgen's defaults.
echo
printf '%-10s %5s %14s %14s %8s\n' "ktx set" face "texkit s" "cmgen s" speed
for input in in1k in4k; do
    rm -rf "$D/tk_ktx" "$D/cm_ktx"
    measure texkit "$T" --bundle "$D/tk_ktx" --bundle-for filament "$D/$input.exr"
    tk_s=$SECONDS_MEDIAN
    measure cmgen cmgen --quiet --format=ktx --size=256 --deploy="$D/cm_ktx" "$D/$input.exr"
    printf '%-10s %5s %14s %14s %7sx\n' "$input" 256 "$tk_s" "$SECONDS_MEDIAN" \
        "$(ratio "$SECONDS_MEDIAN" "$tk_s")"
done
