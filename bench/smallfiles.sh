#!/bin/sh
# The per-file floor of an asset build: 200 small 8-bit textures (256x256
# PNG) to .tx, one process per file through make -j2 (how asset builds run
# converters), mkmip beside maketx in the same loop, with the time of one
# file alone.
#   sh bench/smallfiles.sh            (RUNS=5 for steadier medians)
. "$(dirname "$0")/lib.sh"
need maketx oiiotool idiff make
N=${N:-200}
D="$BENCH_TMP/small"
mkdir -p "$D"
# Twenty distinct textures, each copied ten times under its own name.
i=0
while [ "$i" -lt 20 ]; do
    oiiotool --pattern fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1 \
        256x256 3 --pattern noise:type=uniform:min=0:max=0.2:seed="$i" 256x256 3 --add -d uint8 \
        -o "$D/t$i.png"
    i=$((i + 1))
done
i=20
while [ "$i" -lt "$N" ]; do
    cp "$D/t$((i % 20)).png" "$D/t$i.png"
    i=$((i + 1))
done
rules() { # TOOL SUFFIX: a Makefile converting every file
    printf 'all:'
    i=0
    while [ "$i" -lt "$N" ]; do printf ' t%s.%s.tx' "$i" "$2"; i=$((i + 1)); done
    printf '\n%%.%s.tx: %%.png\n\t%s $< -o $@\n' "$2" "$1"
}
rules maketx m >"$D/maketx.mk"
rules "$TEXKIT_BIN/mkmip" k >"$D/mkmip.mk"

echo "$N files, 256x256 8-bit PNG -> .tx, one process each through make -j2, median of $RUNS"
echo "machine: $(machine)"
printf '%-34s %9s %12s\n' "command" "seconds" "s per file"
row() { printf '%-34s %9s %12s\n' "$1" "$SECONDS_MEDIAN" "$(awk -v t="$SECONDS_MEDIAN" -v n="$2" 'BEGIN { printf "%.4f", t / n }')"; }
measure "maketx one" maketx "$D/t0.png" -o "$D/one.m.tx"
row "maketx, one file" 1; mk1=$SECONDS_MEDIAN
measure "mkmip one" "$TEXKIT_BIN/mkmip" "$D/t0.png" -o "$D/one.k.tx"
row "mkmip, one file" 1; mm1=$SECONDS_MEDIAN
oiiotool "$D/t0.png" -o "$D/t0.jpg"
measure "maketx one jpg" maketx "$D/t0.jpg" -o "$D/jpg.m.tx"
row "maketx, one JPEG" 1; mkj=$SECONDS_MEDIAN
measure "mkmip one jpg" "$TEXKIT_BIN/mkmip" "$D/t0.jpg" -o "$D/jpg.k.tx"
row "mkmip, one JPEG" 1; mmj=$SECONDS_MEDIAN
oiiotool "$D/t0.png" -o "$D/t0.tga"
measure "maketx one tga" maketx "$D/t0.tga" -o "$D/tga.m.tx"
row "maketx, one Targa" 1; mkt=$SECONDS_MEDIAN
measure "mkmip one tga" "$TEXKIT_BIN/mkmip" "$D/t0.tga" -o "$D/tga.k.tx"
row "mkmip, one Targa" 1; mmt=$SECONDS_MEDIAN
oiiotool "$D/t0.png" -o "$D/t0.tif"
measure "maketx one tif" maketx "$D/t0.tif" -o "$D/tif.m.tx"
row "maketx, one TIFF" 1; mkf=$SECONDS_MEDIAN
measure "mkmip one tif" "$TEXKIT_BIN/mkmip" "$D/t0.tif" -o "$D/tif.k.tx"
row "mkmip, one TIFF" 1; mmf=$SECONDS_MEDIAN
measure "maketx, make -j2" sh -c "rm -f '$D'/t*.m.tx; make -s -j2 -C '$D' -f maketx.mk"
row "maketx, make -j2" "$N"; mk_s=$SECONDS_MEDIAN
measure "mkmip, make -j2" sh -c "rm -f '$D'/t*.k.tx; make -s -j2 -C '$D' -f mkmip.mk"
row "mkmip, make -j2" "$N"; mm_s=$SECONDS_MEDIAN
echo
echo "one file: mkmip $(ratio "$mk1" "$mm1")x faster than maketx (goal >= 8, at most 0.05 s: ${mm1} s)"
echo "one JPEG: mkmip $(ratio "$mkj" "$mmj")x faster than maketx (${mmj} s)"
echo "one Targa: mkmip $(ratio "$mkt" "$mmt")x faster than maketx (${mmt} s)"
echo "one TIFF: mkmip $(ratio "$mkf" "$mmf")x faster than maketx (${mmf} s)"
echo "$N files through make -j2: mkmip $(ratio "$mk_s" "$mm_s")x faster than maketx"
if idiff -q -fail 0.004 "$D/one.m.tx" "$D/one.k.tx" >/dev/null 2>&1; then
    echo "level 0 equals maketx's within 1/255: yes"
else
    echo "level 0 equals maketx's within 1/255: NO"
fi
