#!/bin/sh
# The command-line contract every texkit tool keeps: contract.sh TOOL.
# Usage and exit codes, messages on stderr with the tool's name, nothing on
# stdout on failure, no output or temporary file left on failure, inputs
# never destroyed, outputs replaced atomically.
TOOL=$1
shift
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/$TOOL"

# valid_input FILE: an input this tool accepts.
valid_input() {
    make_color_exr "$1" $(valid_size)
}
valid_size() {  # W H of an input this tool accepts
    case $TOOL in
    cube2latlong) echo 16 96 ;;  # a 1x6 strip of 16^2 faces
    latlong2cube | diffuse-convolve) echo 64 32 ;;
    *) echo 32 32 ;;
    esac
}

test_no_arguments_prints_usage_and_exits_2() {
    run "$T"
    assert_rc 2 "$TOOL"
    assert_stdout_empty
    assert_stderr_contains "usage: $TOOL"
}

test_help_goes_to_stdout_and_exits_0() {
    run "$T" --help
    assert_rc 0 "$TOOL --help"
    assertTrue "help lists -o" "grep -q -- '--output' '$CAP/out'"
    assertFalse "nothing on stderr" "[ -s '$CAP/err' ]"
    assertFalse "help offers one input, not a list" "grep -q 'input\\.\\.\\.' '$CAP/out'"
    run "$T" -h
    assert_rc 0 "$TOOL -h"
}

test_version_names_texkit_and_libraries() {
    run "$T" --version
    assert_rc 0 "$TOOL --version"
    assertTrue "version line" "grep -q '^$TOOL (texkit) [0-9]' '$CAP/out'"
    assertTrue "library versions" "grep -q 'OpenImageIO.*OpenEXR.*OpenColorIO' '$CAP/out'"
}

test_unknown_option_is_a_usage_error() {
    valid_input in.exr
    snapshot
    run "$T" --no-such-option in.exr -o out.exr
    assert_clean_failure 2 "$TOOL"
    assert_stderr_contains "$TOOL: unknown option --no-such-option"
    # An unknown option with a value is named, with the nearest real one
    # (it was "input: At Most 1 required but received 2").
    run "$T" in.exr --fix-nan box3 -o out.exr
    assert_clean_failure 2 "$TOOL"
    assert_stderr_contains "unknown option --fix-nan (did you mean --fixnan?)"
    run "$T" in.exr --filtr box -o out.exr
    assert_clean_failure 2 "$TOOL"
    assert_stderr_contains "unknown option --filtr"
}

test_missing_output_is_a_usage_error() {
    valid_input in.exr
    snapshot
    run "$T" in.exr
    assert_clean_failure 2 "$TOOL"
    assert_stderr_contains "-o"
}

test_missing_input_file_exits_1_naming_it() {
    snapshot
    run "$T" missing.exr -o out.exr
    assert_clean_failure 1 "$TOOL"
    assert_stderr_contains "$TOOL: missing.exr: "
}

test_corrupt_inputs_exit_1() {
    printf 'this is text, not a picture\n' >text.png
    : >empty.exr
    valid_input good.exr
    head -c 300 good.exr >truncated.exr
    mkdir folder.exr
    make_png_bomb bomb.png
    make_hdr_bomb bomb.hdr
    # A 140-byte PSD whose header claims 56 channels of 4x4 (896 bytes of
    # texels) over 100 bytes: OpenImageIO reads it as black.
    { printf '8BPS\000\001\000\000\000\000\000\000\000\070\000\000\000\004'
      printf '\000\000\000\004\000\010\000\003'
      head -c 114 /dev/zero; } >short56.psd
    snapshot
    for f in text.png empty.exr truncated.exr folder.exr bomb.png bomb.hdr short56.psd; do
        run "$T" "$f" -o out.exr
        assert_clean_failure 1 "$TOOL"
        assert_stderr_contains "$TOOL: $f: "
    done
}

# DDS and KTX2 files that crashed, overflowed or hung OpenImageIO's reader,
# and headers that claim what the file does not hold (tests/data/gpu,
# made by its make_hostile.py): each is exit 1 naming the file, or, for
# the valid premultiplied ones with alpha 0, no crash; inputs untouched.
test_hostile_gpu_files_are_refused_or_read() {
    cp "$TEXKIT_SOURCE"/tests/data/gpu/*.dds "$TEXKIT_SOURCE"/tests/data/gpu/*.ktx2 .
    sums=$(cksum ./*.dds ./*.ktx2)
    snapshot
    for f in alpha-64bit.dds luminance-zero-mask.dds rg8-zero-mask.dds cube-2g-levels.dds \
        mask-past-texel.dds dxt1-cut-short.dds dx10-cut-short.dds ktx2-level-past-end.ktx2 \
        ktx2-2g-levels.ktx2 ktx2-wrong-length.ktx2; do
        run "$T" "$f" -o out.exr
        assert_clean_failure 1 "$TOOL"
        assert_stderr_contains "$TOOL: $f: "
    done
    for f in dxt2-alpha0.dds dxt4-alpha0.dds; do
        run "$T" "$f" -o out.exr
        assertTrue "$f: exit 0 or 1, was $RC ($(stderr_text))" "[ $RC -le 1 ]"
        rm -f out.exr
    done
    assertEquals "inputs untouched" "$sums" "$(cksum ./*.dds ./*.ktx2)"
}

# Standard output or a /dev/fd/N output that is an input (1>>in.exr,
# 7<>in.exr) is refused by the descriptor's identity, as named files are.
test_stream_output_onto_an_input_is_refused() {
    valid_input in.exr
    before=$(cksum <in.exr)
    snapshot
    "$T" in.exr -o - 2>"$CAP/err" 1>>in.exr </dev/null
    RC=$?
    assert_rc 2 "$TOOL -o - 1>>in.exr"
    assert_stderr_contains "is the input"
    "$T" in.exr -o /dev/fd/7 >"$CAP/out" 2>"$CAP/err" 7<>in.exr </dev/null
    RC=$?
    assert_clean_failure 2 "$TOOL"
    assertEquals "input untouched" "$before" "$(cksum <in.exr)"
}

test_failure_writes_nothing_to_stdout() {
    snapshot
    run "$T" missing.exr -o -
    assert_clean_failure 1 "$TOOL"
}

test_output_equal_to_input_is_refused() {
    valid_input in.exr
    before=$(cksum <in.exr)
    snapshot
    run "$T" in.exr -o in.exr
    assert_clean_failure 2 "$TOOL"
    run "$T" in.exr -o ./in.exr
    assert_clean_failure 2 "$TOOL"
    assertEquals "input untouched" "$before" "$(cksum <in.exr)"
}

test_missing_output_folder_exits_1() {
    valid_input in.exr
    snapshot
    run "$T" in.exr -o no/such/folder/out.exr
    assert_clean_failure 1 "$TOOL"
}

test_read_only_output_folder_exits_1() {
    # Root writes anywhere, so as root the tool runs as nobody (setpriv);
    # skipped where nobody cannot run the build (a build under /root).
    valid_input in.exr
    mkdir ro
    chmod 555 ro
    chmod 755 "$WORK"
    chmod 644 in.exr
    as=""
    if [ "$(id -u)" = 0 ]; then
        as="setpriv --reuid=65534 --regid=65534 --clear-groups"
        $as "$T" --version >/dev/null 2>&1 || startSkipping
    fi
    snapshot
    run $as "$T" in.exr -o ro/out.exr
    assert_clean_failure 1 "$TOOL"
    assert_stderr_contains "ro/out.exr"
    assertEquals "nothing in the folder" "" "$(ls -A ro)"
}

test_full_disk_exits_1_leaving_nothing() {
    # A 16 KiB tmpfs fills up mid-write; needs root and a kernel that lets
    # this container mount (skipped otherwise).
    set -- $(valid_size)
    make_color_exr big.exr $(($1 * 8)) $(($2 * 8))
    mkdir full
    if [ "$(id -u)" != 0 ] || ! mount -t tmpfs -o size=16k tmpfs full 2>/dev/null; then
        startSkipping
    fi
    snapshot
    run "$T" big.exr -o full/out.exr
    assert_clean_failure 1 "$TOOL"
    assert_stderr_contains "full/out.exr"
    assert_stderr_contains "No space left"
    assertEquals "nothing in the full folder" "" "$(ls -A full)"
    umount full 2>/dev/null
}

test_failure_keeps_the_existing_output() {
    valid_input in.exr
    echo old >out.exr
    snapshot
    run "$T" missing.exr -o out.exr
    assert_clean_failure 1 "$TOOL"
    assertEquals "old output kept" "old" "$(cat out.exr)"
}

test_success_replaces_the_output_atomically() {
    valid_input in.exr
    echo old >out.exr
    run "$T" in.exr -o out.exr
    assert_rc 0 "$TOOL in.exr -o out.exr"
    assertNotEquals "output replaced" "old" "$(head -c 3 out.exr)"
    assertEquals "only input and output remain" "in.exr out.exr" "$(ls -A | tr '\n' ' ' | sed 's/ $//')"
    assertFalse "success prints nothing on stdout" "[ -s '$CAP/out' ]"
}

test_bad_option_values_are_usage_errors() {
    valid_input in.exr
    snapshot
    for opt in "--threads -1" "--fixnan zero" "--max-memory lots" "-d int7" "--format xyz"; do
        # shellcheck disable=SC2086
        run "$T" in.exr -o out.exr $opt
        assert_clean_failure 2 "$TOOL"
    done
}

test_memory_budget_refuses_large_input() {
    valid_input in.exr
    snapshot
    # (texrender's own render is checked first, from the command line: a
    # 1x1 render fits the budget, so the input is what is refused. The
    # tools that stream hold a row at least: 384 bytes here.)
    extra=""
    [ "$TOOL" = texrender ] && extra="--size 1x1"
    # shellcheck disable=SC2086
    run "$T" in.exr -o out.exr --max-memory 300 $extra
    assert_clean_failure 1 "$TOOL"
    assert_stderr_contains "max-memory"
}

# The tools that stream (mkmip, mksat and bump2normal to an EXR) hold a
# few bands and the budget bounds those, so an input larger than the
# budget runs, to the same texels; an output that gathers the image
# (TIFF, PNG) is refused as before.
test_streaming_runs_are_budgeted_by_what_they_hold() {
    case $TOOL in
    mkmip) held="s.tif" ;;
    mksat) held="s.tif --offset none" ;;
    bump2normal) held="s.png" ;;
    *) startSkipping; return 0 ;;
    esac
    make_color_exr big.exr 512 512  # 3 MiB as float
    "$T" big.exr -o whole.exr 2>"$CAP/err"
    assertEquals "$TOOL big.exr: $(stderr_text)" 0 $?
    run "$T" big.exr -o s.exr --max-memory 2M
    assert_rc 0 "$TOOL -o s.exr --max-memory 2M"
    assertTrue "the same texels" "idiff -fail 0 -warn 0 whole.exr s.exr >/dev/null"
    snapshot
    # shellcheck disable=SC2086
    run "$T" big.exr -o $held --max-memory 2M
    assert_clean_failure 1 "$TOOL"
    assert_stderr_contains "max-memory"
}

test_nan_input_is_refused_by_default() {
    # One NaN pixel pasted into an otherwise valid image.
    oiiotool --pattern constant:color=nan,nan,nan 1x1 3 -d float -o nan1.exr
    oiiotool nan1.exr --pattern constant:color=0.5,0.5,0.5 $(valid_size | tr ' ' x) 3 -d float \
        --paste +3+2 -o nan.exr
    snapshot
    run "$T" nan.exr -o out.exr
    assert_clean_failure 1 "$TOOL"
    assert_stderr_contains "NaN"
    assert_stderr_contains "(3, 2)"
    run "$T" nan.exr -o out.exr --fixnan black
    assert_rc 0 "$TOOL --fixnan black"
}

# Finite input at the ends of a float's range (+-3.4e38) gives finite
# output (sums saturate at the largest float, a half's at 65504) or a
# refusal that names the file; never NaN or Inf.
test_huge_finite_input_gives_finite_output_or_a_clear_refusal() {
    make_huge_exr huge.exr $(valid_size)
    snapshot
    run "$T" huge.exr -o out.exr
    if [ "$RC" -eq 0 ]; then
        assertEquals "NaN/Inf values from finite input" 0 "$(nonfinite_count out.exr)"
    else
        assert_clean_failure 1 "$TOOL"
        assert_stderr_contains "$TOOL: huge.exr: "
    fi
}

test_progress_bar_under_a_terminal_only() {
    # script(1) gives the tool a pseudo-terminal: stderr is one, so a bar is
    # drawn; stdout, redirected to a file, stays empty. Not a terminal: no
    # bar unless --progress; -q never.
    valid_input in.exr
    script -qec "'$T' in.exr -o out.exr >pty-stdout" pty-log </dev/null >/dev/null
    assertTrue "a bar under a terminal" "grep -q '$TOOL: \[#*  *\] [0-9]*%' pty-log"
    assertTrue "the bar reaches 100%" "grep -q '\] 100%' pty-log"
    assertFalse "nothing on stdout" "[ -s pty-stdout ]"
    "$T" in.exr -o out.exr 2>err-plain
    assertFalse "no bar when stderr is a file" "[ -s err-plain ]"
    "$T" --progress in.exr -o out.exr 2>err-forced
    assertTrue "--progress draws it anyway" "grep -q '\] 100%' err-forced"
    script -qec "'$T' -q in.exr -o out.exr" pty-quiet </dev/null >/dev/null
    assertFalse "-q: no bar" "grep -q '%' pty-quiet"
}

test_verbose_says_what_is_read_and_written() {
    valid_input in.exr
    set -- $(valid_size)
    run "$T" -v in.exr -o out.exr
    assert_rc 0 "$TOOL -v"
    assert_stdout_empty
    assert_stderr_contains "$TOOL: reading in.exr: $1x$2, 3 channels (R,G,B), openexr float"
    assert_stderr_contains "$TOOL: wrote out.exr: "
    assertTrue "and what is done between" "[ \$(wc -l <'$CAP/err') -ge 3 ]"
    run "$T" in.exr -o out.exr
    assertFalse "silent without -v" "[ -s '$CAP/err' ]"
}

test_same_bytes_for_any_thread_count_and_run() {
    valid_input in.exr
    "$T" in.exr -o out.exr --threads 1 2>/dev/null && mv out.exr t1.exr
    "$T" in.exr -o out.exr --threads 2 2>/dev/null && mv out.exr t2.exr
    "$T" in.exr -o out.exr 2>/dev/null && mv out.exr t0.exr
    assertTrue "--threads 1 and 2 give the same bytes" "cmp -s t1.exr t2.exr"
    assertTrue "a second run gives the same bytes" "cmp -s t1.exr t0.exr"
}

test_sigterm_mid_run_leaves_no_partial_output() {
    # An input 64 times the valid size on each axis keeps the tool busy for
    # about a second; SIGTERM comes after 0.2 s, while it reads or writes.
    set -- $(valid_size)
    make_color_exr big.exr $(($1 * 64)) $(($2 * 64))
    snapshot
    "$T" big.exr -o out.exr 2>"$CAP/err" &
    pid=$!
    sleep 0.2
    kill -TERM $pid 2>/dev/null
    wait $pid
    rc=$?
    if [ $rc -eq 0 ]; then
        assertTrue "finished before the signal: a whole output" "iinfo out.exr >/dev/null"
    else
        assertEquals "killed by SIGTERM" 143 "$rc"
        assertEquals "nothing left behind" "" "$(new_files)"
    fi
}

test_eight_runs_at_once_into_one_folder() {
    valid_input in.exr
    pids=""
    for i in 1 2 3 4 5 6 7 8; do
        # Two runs share each output name, as racing make rules would.
        "$T" in.exr -o "out$((i % 4)).exr" 2>>"$CAP/err" &
        pids="$pids $!"
    done
    for p in $pids; do wait "$p" || fail "a concurrent run failed: $(stderr_text)"; done
    assertEquals "four outputs, no temporary files" "in.exr out0.exr out1.exr out2.exr out3.exr" \
        "$(ls -A | sort | tr '\n' ' ' | sed 's/ $//')"
    for i in 0 1 2 3; do
        assertTrue "out$i.exr is complete and equal to out0" "idiff -fail 0 out0.exr out$i.exr >/dev/null"
    done
}

# Outputs that are not regular files are streams: a device or FIFO is
# written to, never replaced; /dev/full is a write error.
test_device_fifo_and_stdout_outputs_stay_what_they_are() {
    [ "$(id -u)" = 0 ] || startSkipping  # only root could replace /dev/null
    valid_input in.exr
    "$T" in.exr -o ref.exr 2>/dev/null
    snapshot
    run "$T" in.exr -o /dev/null
    assert_rc 0 "$TOOL -o /dev/null"
    assertTrue "/dev/null is still a device" "[ -c /dev/null ]"
    run "$T" in.exr -o /dev/full
    assert_rc 1 "$TOOL -o /dev/full"
    assert_stderr_contains "No space left"
    assertTrue "/dev/full is still a device" "[ -c /dev/full ]"
    "$T" in.exr -o /dev/stdout >"$CAP/stdout.exr" 2>"$CAP/err"
    assertEquals "-o /dev/stdout exits 0: $(stderr_text)" 0 $?
    assertTrue "/dev/stdout carries the image" "idiff -fail 0 ref.exr '$CAP/stdout.exr' >/dev/null"
    mkfifo "$CAP/fifo"
    cat "$CAP/fifo" >"$CAP/fifo.exr" &
    reader=$!
    run "$T" in.exr -o "$CAP/fifo"
    wait $reader
    assert_rc 0 "$TOOL -o FIFO"
    assertTrue "the FIFO is still a FIFO" "[ -p '$CAP/fifo' ]"
    assertTrue "the FIFO carried the image" "idiff -fail 0 ref.exr '$CAP/fifo.exr' >/dev/null"
    assertEquals "nothing new in the folder" "" "$(new_files)"
}

# A FIFO and /dev/stdin on a pipe are read as streams, like '-'.
test_fifo_and_dev_stdin_inputs_are_streams() {
    valid_input in.exr
    "$T" in.exr -o ref.exr 2>/dev/null
    mkfifo fifo.exr
    cat in.exr >fifo.exr &
    run "$T" fifo.exr -o a.exr
    assert_rc 0 "$TOOL FIFO"
    run_stdin in.exr "$T" /dev/stdin -o b.exr
    assert_rc 0 "$TOOL /dev/stdin"
    assertTrue "FIFO input gives the same image" "idiff -fail 0 ref.exr a.exr >/dev/null"
    assertTrue "/dev/stdin gives the same image" "idiff -fail 0 ref.exr b.exr >/dev/null"
}

test_output_through_a_link_to_the_input_is_refused() {
    valid_input in.exr
    ln -s in.exr link.exr
    before=$(cksum <in.exr)
    snapshot
    run "$T" in.exr -o link.exr
    assert_clean_failure 2 "$TOOL"
    assertEquals "input untouched" "$before" "$(cksum <in.exr)"
    assertTrue "the link is still a link" "[ -L link.exr ]"
}

# A legal 244-byte name: the unfinished output has no name of its own.
test_a_long_output_name_works() {
    valid_input in.exr
    name=$(printf 'x%.0s' $(seq 1 240)).exr
    run "$T" in.exr -o "$name"
    assert_rc 0 "$TOOL -o (244 bytes)"
    assertEquals "just the input and the output" "2" "$(ls -A | wc -l)"
}

test_killed_mid_run_leaves_nothing() {
    set -- $(valid_size)
    make_color_exr big.exr $(($1 * 64)) $(($2 * 64))
    snapshot
    "$T" big.exr -o out.exr 2>"$CAP/err" &
    pid=$!
    # (kill fails when the run ends between the check and the signal: then
    # it finished, as below.)
    if wait_writing $pid && kill -KILL $pid 2>/dev/null; then
        wait $pid
        rc=$?
        # kill succeeds on a run that has just exited and is not yet
        # reaped: then it finished (0), and its output is checked below.
        [ $rc = 0 ] || assertEquals "killed" 137 $rc
    else
        wait $pid  # done before we could catch it writing
    fi
    [ -e out.exr ] && assertTrue "a finished output is whole" "iinfo out.exr >/dev/null"
    assertEquals "no temporary left" "" "$(new_files | grep -v '^out.exr$')"
}

test_help_and_version_into_a_full_or_closed_stdout_exit_1() {
    for opt in --help --version; do
        "$T" $opt >/dev/full 2>"$CAP/err"
        assertEquals "$opt >/dev/full" 1 $?
        "$T" $opt >&- 2>"$CAP/err"
        assertEquals "$opt >&-" 1 $?
        assert_stderr_contains "cannot write standard output"
    done
}

test_source_date_epoch() {
    valid_input in.exr
    SOURCE_DATE_EPOCH=1700000000 "$T" in.exr -o out.exr 2>/dev/null && mv out.exr a.exr
    SOURCE_DATE_EPOCH=1700000000 "$T" in.exr -o out.exr 2>/dev/null && mv out.exr b.exr
    assertTrue "a date gives the same bytes every run" "cmp -s a.exr b.exr"
    snapshot
    for bad in 99999999999999999 -5 12abc 253402300800; do
        SOURCE_DATE_EPOCH=$bad run "$T" in.exr -o c.exr
        assert_clean_failure 2 "$TOOL"
        assert_stderr_contains "SOURCE_DATE_EPOCH"
    done
}

test_compression_the_format_cannot_store_is_a_usage_error() {
    valid_input in.exr
    snapshot
    for case in "x.tif piz" "x.tif b44" "x.tif bogus" "x.png bogus" "x.exr bogus" "x.exr zip:12" "x.tif none:3"; do
        set -- $case
        case $TOOL in mkmip) [ "${1#*.}" = png ] && continue ;; esac  # a texture is EXR or TIFF
        run "$T" in.exr -o "$1" --compression "$2"
        assert_clean_failure 2 "$TOOL"
        assert_stderr_contains "--compression"
    done
}

test_numbers_refuse_nan_infinities_and_garbage() {
    valid_input in.exr
    snapshot
    for opt in "--threads 100000" "--threads 2x" "--threads nan" "--max-memory 0x10" \
        "--max-memory 1e-30" "--max-memory 0" "--max-memory 5Q"; do
        # shellcheck disable=SC2086
        run "$T" in.exr -o out.exr $opt
        assert_clean_failure 2 "$TOOL"
    done
}

# What --max-memory bounds (man mkmip): each image or table, so the whole
# run peaks at about 7 times the budget plus the libraries' own. An input
# of half the budget, in each tool's costliest mode.
test_peak_memory_stays_within_the_documented_bound() {
    [ -x /usr/bin/time ] || fail "/usr/bin/time missing: run scripts/install-deps.sh"
    # AddressSanitizer's shadow memory and quarantine are not the tool's.
    if grep -q __asan_init "$T"; then
        startSkipping
        return 0
    fi
    set -- $(valid_size)
    k=$((1152 / $1))
    [ "$TOOL" = cube2latlong ] && k=20  # its lat-long output is 2.7 times its input
    [ "$1" = 64 ] && k=25
    make_color_exr big.exr $(($1 * k)) $(($2 * k))
    case $TOOL in
    mkmip) extra="--layout williams" ;;
    diffuse-convolve) extra="--method exact --width 64" ;;
    texfilter) extra="--filter exact --size 256x256" ;;
    *) extra="" ;;
    esac
    # shellcheck disable=SC2086
    /usr/bin/time -f %M -o "$CAP/peak" "$T" big.exr -o out.exr --max-memory 32M $extra 2>"$CAP/err"
    assertEquals "runs under a 32M budget: $(stderr_text)" 0 $?
    peak=$(tail -n 1 "$CAP/peak")
    assertTrue "peak ${peak} KiB is within 7 x 32 MiB + 64 MiB" "[ $peak -le $(((7 * 32 + 64) * 1024)) ]"
}

run_shunit2
