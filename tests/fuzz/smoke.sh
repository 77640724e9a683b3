#!/bin/sh
# smoke.sh FUZZER SOURCE: a short libFuzzer run over seeds for each of the
# target's entry points (a selector byte, then the data): small EXRs made by
# oiiotool, an SH text, layout sizes, option words, numbers and patterns, a
# PNG, JPEGs and Targas (texkit's own readers), DDS and KTX2 files (tests/data/gpu), a TIFF and a progressive JPEG (texkit's
# structure checks). Fails on any crash, leak, timeout or sanitizer
# report (libFuzzer exits non-zero and leaves a crash-* file).
set -eu
FUZZ=$1
SOURCE=$2
WORK=$(mktemp -d "${TMPDIR:-/tmp}/texkit-fuzz.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
mkdir "$WORK/seeds"
seed() {  # NAME SELECTOR FILE
    { printf "\\$(printf '%03o' "$2")"; cat "$3"; } >"$WORK/seeds/$1"
}
oiiotool --pattern checker:width=4:height=4 16x96 3 -d half -o "$WORK/strip.exr"
oiiotool --pattern noise 32x16 4 -d float --tile 16 16 -o "$WORK/tiled.exr"
for f in strip tiled; do
    seed "read-$f" 0 "$WORK/$f.exr"
    seed "pre-$f" 1 "$WORK/$f.exr"
done
# The damaged-file corpus as seeds too with FUZZ_DAMAGED=1 (cli.damaged runs
# every file through every tool already; under ASan a few of them keep
# OpenEXR's destructors busy for 20 s, which libFuzzer counts as a hang).
CORPUS="$SOURCE/../shared/corpus/openexr-damaged"
if [ "${FUZZ_DAMAGED:-0}" = 1 ] && [ -d "$CORPUS" ]; then
    for f in "$CORPUS"/*; do
        case "$f" in *LICENSE* | *README*) continue ;; esac
        [ "$(wc -c <"$f")" -lt 200000 ] || continue
        seed "damaged-$(basename "$f")" 0 "$f"
    done
fi
printf '\000\001\000\140\000\000\001\002\000' >"$WORK/layout"; seed layout 2 "$WORK/layout"
printf '0 0 1 2 3\n1 -1 0.5 0.5 0.5\n1 0 1 1 1\n1 1 0 0 0\n' >"$WORK/sh"; seed sh 3 "$WORK/sh"
printf 'in.exr\n-o\nout.exr\n--threads\n2\n--max-memory\n8G\n--number\n12' >"$WORK/opts"
seed opts 4 "$WORK/opts"
printf '1.5\n-2e3\nnan\n0,0,1\n256x256\n8G\n512M\nlvl_#.exr\n0,0,1,0,0,1,1,1' >"$WORK/numbers"
seed numbers 5 "$WORK/numbers"
oiiotool --pattern noise 8x8 3 -d uint8 -o "$WORK/small.png"
oiiotool --pattern noise 8x8 3 -d uint8 -o "$WORK/small.tif"
oiiotool --pattern noise 16x16 3 -d uint8 --attrib jpeg:progressive 1 -o "$WORK/small.jpg"
seed png 6 "$WORK/small.png"
seed tif 7 "$WORK/small.tif"
seed jpg 7 "$WORK/small.jpg"
oiiotool --pattern noise 16x8 1 -d uint8 -o "$WORK/grey.jpg"
seed read-jpg 9 "$WORK/small.jpg"
seed read-grey-jpg 9 "$WORK/grey.jpg"
oiiotool --pattern noise 16x8 4 -d uint8 -o "$WORK/rgba.tga"
oiiotool --pattern noise 16x8 3 -d uint8 --compression rle -o "$WORK/rle.tga"
seed read-tga 10 "$WORK/rgba.tga"
seed read-rle-tga 10 "$WORK/rle.tga"
oiiotool --pattern noise 16x8 4 -d uint16 --tile 16 16 -o "$WORK/tiled.tif"
oiiotool --pattern noise 16x8 1 -d float --compression lzw -o "$WORK/grey.tif"
seed read-tif 11 "$WORK/small.tif"
seed read-tiled-tif 11 "$WORK/tiled.tif"
seed read-grey-tif 11 "$WORK/grey.tif"
# texkit's own DDS and KTX2 reader: the hostile reproductions and files
# texkit writes.
for f in "$SOURCE"/tests/data/gpu/*.dds "$SOURCE"/tests/data/gpu/*.ktx2; do
    seed "gpu-$(basename "$f")" 8 "$f"
done
cd "$WORK"
ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
    "$FUZZ" -max_total_time="${FUZZ_SECONDS:-60}" -timeout=20 -rss_limit_mb=4096 \
    -max_len=300000 -print_final_stats=1 "$WORK/seeds" 2>"$WORK/log" || {
    tail -60 "$WORK/log" >&2
    exit 1
}
grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$WORK/log"
