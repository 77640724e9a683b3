# Shared helpers for the side-by-side benchmarks. Source it.
#   TEXKIT_BIN  folder of the built tools (default: build/bin)
#   RUNS        runs per command; the median is reported (default 3)
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TEXKIT_BIN=${TEXKIT_BIN:-$ROOT/build/bin}
RUNS=${RUNS:-3}
BENCH_TMP=$(mktemp -d "${TMPDIR:-/tmp}/texkit-bench.XXXXXX")
trap 'rm -rf "$BENCH_TMP"' EXIT INT TERM

need() {
    for t in "$@"; do
        command -v "$t" >/dev/null 2>&1 || { echo "bench: $t not found (sh scripts/install-deps.sh --bench)" >&2; exit 1; }
    done
}
need /usr/bin/time

machine() {
    printf '%s, %s cores, %s GiB\n' \
        "$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)" \
        "$(nproc)" "$(awk '/MemTotal/ {printf "%.0f", $2/1048576}' /proc/meminfo)"
}

# measure NAME CMD...: runs CMD RUNS times; sets SECONDS_MEDIAN, KB_MEDIAN.
measure() {
    _name=$1; shift
    : >"$BENCH_TMP/times"
    _i=0
    while [ "$_i" -lt "$RUNS" ]; do
        /usr/bin/time -f "%e %M" -o "$BENCH_TMP/one" "$@" >/dev/null 2>"$BENCH_TMP/err" || {
            echo "bench: $_name failed:" >&2; cat "$BENCH_TMP/err" >&2; exit 1; }
        cat "$BENCH_TMP/one" >>"$BENCH_TMP/times"
        _i=$((_i + 1))
    done
    SECONDS_MEDIAN=$(sort -n -k1,1 "$BENCH_TMP/times" | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    KB_MEDIAN=$(sort -n -k2,2 "$BENCH_TMP/times" | awk '{a[NR]=$2} END {print a[int((NR+1)/2)]}')
}

# data_file PACKAGE PATH: a file of a Debian data package (colobot's
# textures, Blender's HDRIs), installed or unpacked here with apt-get
# download.
data_file() {
    if [ -f "$2" ]; then echo "$2"; return; fi
    if [ ! -d "$BENCH_TMP/pkg-$1" ]; then
        (cd "$BENCH_TMP" && apt-get download "$1" >/dev/null 2>&1) \
            || { echo "bench: cannot get $1 (apt-get download)" >&2; exit 1; }
        dpkg-deb -x "$BENCH_TMP"/"$1"_*.deb "$BENCH_TMP/pkg-$1"
    fi
    echo "$BENCH_TMP/pkg-$1$2"
}

ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }'; }

# A 4096x4096-style float RGB EXR with photographic detail: OpenEXR's
# sample HDR photograph when shared/ has it, else a synthetic scene; a
# little film grain so every texel differs, as in a real photograph.
make_photo() {  # FILE SIZE [GRAIN]   GRAIN: film-grain stddev, default 0.05
    _src="$ROOT/../shared/data/openexr-images/KernerEnvLatLong.exr"
    _grain=${3:-0.05}
    if [ -f "$_src" ]; then
        set -- "$1" "$2" "$_src" --ch R,G,B --resize "$2x$2"
    else
        set -- "$1" "$2" --pattern fill:topleft=4,3,2:topright=0.2,0.3,0.5:bottomleft=0.05,0.05,0.04:bottomright=1,0.9,0.7 "$2x$2" 3 \
            --pattern checker:width=97:height=61:color1=1,1,1:color2=0.3,0.35,0.4 "$2x$2" 3 --mul
    fi
    _out=$1 _size=$2
    shift 2
    if [ "$_grain" = 0 ]; then
        oiiotool "$@" -d float -o "$_out"
    else
        oiiotool "$@" --pattern noise:type=gaussian:mean=1:stddev="$_grain" "${_size}x$_size" 3 \
            --mul -d float -o "$_out"
    fi
}

# A lat-long environment: OpenEXR's Kerner lat-long photograph when shared/
# has it, else the synthetic photo stretched to 2:1.
make_latlong() {  # FILE WIDTH TYPE   TYPE: half or float
    _src="$ROOT/../shared/data/openexr-images/KernerEnvLatLong.exr"
    if [ -f "$_src" ]; then
        oiiotool "$_src" --ch R,G,B --resize "$2x$(($2 / 2))" -d "$3" -o "$1"
    else
        [ -f "$BENCH_TMP/latlong-src.exr" ] || make_photo "$BENCH_TMP/latlong-src.exr" 1024 0
        oiiotool "$BENCH_TMP/latlong-src.exr" --resize "$2x$(($2 / 2))" -d "$3" -o "$1"
    fi
}
