# Shared helpers for texkit's shunit2 CLI tests. Source it, define tests,
# then call run_shunit2. Needs TEXKIT_BIN (the folder of the built tools)
# and SHUNIT2 (the shunit2 script), both passed in by ctest.
: "${TEXKIT_BIN:?set TEXKIT_BIN to the folder of the built tools}"
: "${SHUNIT2:=$(command -v shunit2)}"
export LC_ALL=C

# Every test runs in a fresh folder WORK; captured output lives outside it,
# in CAP, so "no file left behind" can be checked by listing WORK.
setUp() {
    WORK=$(mktemp -d "${TMPDIR:-/tmp}/texkit-cli.XXXXXX")
    CAP=$(mktemp -d "${TMPDIR:-/tmp}/texkit-cap.XXXXXX")
    cd "$WORK" || exit 1
}
tearDown() {
    cd / && rm -rf "$WORK" "$CAP"
}

# run CMD...: runs it with stdout/stderr captured; sets RC.
run() {
    "$@" >"$CAP/out" 2>"$CAP/err" </dev/null
    RC=$?
}
# run_stdin FILE CMD...: the same with FILE on standard input.
run_stdin() {
    _in=$1; shift
    "$@" >"$CAP/out" 2>"$CAP/err" <"$_in"
    RC=$?
}
stdout_file() { echo "$CAP/out"; }
stderr_text() { cat "$CAP/err"; }

snapshot() { ls -A "$WORK" | sort >"$CAP/before"; }
# Files in WORK that were not there at the last snapshot.
new_files() { ls -A "$WORK" | sort | comm -13 "$CAP/before" -; }

assert_rc() {
    assertEquals "exit code of: $2 (stderr: $(stderr_text))" "$1" "$RC"
}
assert_stdout_empty() {
    assertFalse "stdout must be empty on failure" "[ -s '$CAP/out' ]"
}
# assert_messages TOOL: every stderr line starts with "TOOL: ".
assert_messages() {
    assertTrue "expected a message on stderr" "[ -s '$CAP/err' ]"
    _bad=$(grep -v "^$1: " "$CAP/err" | head -1)
    assertEquals "stderr line without '$1: ' prefix" "" "$_bad"
}
# assert_clean_failure RC TOOL: the run failed with RC, said why on stderr
# with the tool's prefix, printed nothing on stdout, left no new file.
assert_clean_failure() {
    assert_rc "$1" "$2"
    assert_stdout_empty
    assert_messages "$2"
    assertEquals "files left behind" "" "$(new_files)"
}
assert_stderr_contains() {
    assertTrue "stderr should contain '$1', was: $(stderr_text)" \
        "grep -qF -- '$1' '$CAP/err'"
}

# Test inputs, made on the fly.
make_color_exr() {  # FILE W H: photographic-ish float RGB noise
    oiiotool --pattern noise:type=uniform:min=0.05:max=1 "${2:-64}x${3:-64}" 3 \
        -d float -o "$1"
}
make_color_png() {  # FILE W H
    oiiotool --pattern checker:width=8:height=8 "${2:-64}x${3:-64}" 3 -d uint8 -o "$1"
}
# A PNG whose header claims 200000x200000 RGB (CRC precomputed), 57 bytes.
make_png_bomb() {
    printf '\211PNG\r\n\032\n\000\000\000\015IHDR\000\003\015\100\000\003\015\100\010\002\000\000\000' >"$1"
    printf '\166\131\037\135\000\000\000\000IDAT\065\257\006\036\000\000\000\000IEND\256\102\140\202' >>"$1"
}
make_hdr_bomb() {
    printf '#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 200000 +X 200000\n' >"$1"
}
have() { command -v "$1" >/dev/null 2>&1; }

# wait_writing PID: waits (up to 8 s) until the process holds its unfinished
# output open: an unnamed file in WORK (O_TMPFILE, shown as "WORK/#N
# (deleted)"), or a named ".texkit-" temporary where the filesystem has none.
wait_writing() {
    _i=0
    while [ $_i -lt 400 ]; do
        ls -l "/proc/$1/fd" 2>/dev/null | grep -q -e "$WORK/#.*(deleted)" -e "$WORK/\.texkit-" && return 0
        kill -0 "$1" 2>/dev/null || return 1
        sleep 0.02
        _i=$((_i + 1))
    done
    return 1
}

# A smooth lat-long that differs in every direction (corner colours).
make_latlong() {  # FILE W
    oiiotool --pattern "fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1" \
        "$2x$(($2 / 2))" 3 -d float -o "$1"
}

# RMS error between two images' RGB, tone-mapped x/(1+x).
rms() {
    oiiotool "$1" --ch R,G,B --dup --addc 1 --div "$2" --ch R,G,B --dup --addc 1 --div \
        --diff 2>&1 | sed -n 's/^ *RMS error = *//p'
}

# nonfinite_count FILE: how many NaN and Inf values the image holds (by
# OpenImageIO's statistics, independent of texkit's reader, which refuses
# them).
nonfinite_count() {
    oiiotool --stats "$1" 2>&1 | sed -n 's/^ *Stats \(NanCount\|InfCount\): *//p' |
        tr ' ' '\n' | awk '{ n += $1 } END { print n + 0 }'
}

# make_huge_exr FILE W H: finite texels at the ends of a float's range,
# +-3.4e38 in alternating columns.
make_huge_exr() {
    oiiotool --pattern constant:color=3.4e38,3.4e38,3.4e38 "$2x$3" 3 -d float \
        --pattern checker:width=1:height=$3:color1=1,1,1:color2=-1,-1,-1 "$2x$3" 3 --mul \
        -d float -o "$1"
}

# refused_untouched TOOL CMD...: the run is a usage error (exit 2) that
# leaves every file in WORK byte for byte as it was, and adds none.
refused_untouched() {
    _tool=$1; shift
    snapshot
    (cd "$WORK" && ls -A | sort | while read -r f; do [ -f "$f" ] && cksum "$f"; done) >"$CAP/sums"
    run "$@"
    assert_clean_failure 2 "$_tool"
    (cd "$WORK" && ls -A | sort | while read -r f; do [ -f "$f" ] && cksum "$f"; done) >"$CAP/sums2"
    assertTrue "every file untouched by: $*" "cmp -s '$CAP/sums' '$CAP/sums2'"
}

run_shunit2() {
    # shellcheck disable=SC1090
    . "$SHUNIT2"
}
