#!/bin/sh
# mksat's own behaviour: types and defaults, offsets in the metadata,
# refusals that say what to do, exactness checked against oiiotool.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/mksat"

test_defaults_follow_the_input() {
    make_color_png in.png 40 30
    run "$T" in.png -o s.exr
    assert_rc 0 "8-bit input"
    assertTrue "uint32 table: $(iinfo s.exr)" "iinfo s.exr | grep -q 'uint openexr'"
    make_color_exr in.exr 40 30
    run "$T" in.exr -o f.exr
    assert_rc 0 "float input"
    assertTrue "float table" "iinfo f.exr | grep -q 'float openexr'"
    assertTrue "offsets stored" "iinfo -v f.exr | grep -q 'texkit:sat_offset'"
}

test_last_texel_is_the_total() {
    # The bottom-right texel of an inclusive table is the sum of all texels:
    # 851 texels of 51/255, 102/255, 153/255.
    oiiotool --pattern constant:color=0.2,0.4,0.6 37x23 3 -d uint8 -o c.png
    run "$T" c.png -o s.tif --type double --offset none
    assert_rc 0 "mksat"
    v=$(oiiotool s.tif --crop 1x1+36+22 --printstats | sed -n 's/^ *Stats Max: *//p')
    assertTrue "totals 170.2 340.4 510.6, got $v" \
        "echo '$v' | awk '{ exit !((\$1 - 170.2)^2 + (\$2 - 340.4)^2 + (\$3 - 510.6)^2 < 1e-6) }'"
}

test_verify_reports_exact_integer_tables() {
    make_color_png in.png 64 64
    run "$T" in.png -o s.exr --verify --squared
    assert_rc 0 "--verify"
    assert_stderr_contains "mksat: verify: worst relative box-sum error 0 over"
    assertTrue "six channels" "iinfo s.exr | grep -q '6 channel'"
}

test_refusals_say_what_to_do() {
    make_color_exr in.exr 16 16
    make_color_png in.png 16 16
    snapshot
    run "$T" in.exr -o s.tif
    assert_clean_failure 2 mksat
    assert_stderr_contains ".exr"
    run "$T" in.exr -o s.exr --type double
    assert_clean_failure 2 mksat
    assert_stderr_contains ".tif"
    run "$T" in.exr -o s.exr --type uint32
    assert_clean_failure 2 mksat
    run "$T" in.png -o s.png
    assert_clean_failure 2 mksat
    run "$T" in.exr -o s.exr --offset median
    assert_clean_failure 2 mksat
    run "$T" in.exr -o d.tif --type double
    assert_rc 0 "double to TIFF"
    assertTrue "double tiff" "iinfo d.tif | grep -q double"
}

test_stdin_and_stdout() {
    make_color_png in.png 32 32
    run "$T" in.png -o ref.exr
    run_stdin in.png "$T" - -o - 
    assert_rc 0 "pipe"
    cp "$(stdout_file)" piped.exr
    run idiff -fail 0 ref.exr piped.exr
    assert_rc 0 "stdin/stdout table equals the file's"
}

# Sums past the largest float are refused with the table type that holds
# them (a float table stored Inf, and box sums from it NaN); a double
# table of the same input verifies exactly.
test_sums_past_the_float_range_are_refused_naming_double() {
    make_huge_exr big.exr 64 64
    snapshot
    run "$TEXKIT_BIN/mksat" big.exr -o sat.exr
    assert_clean_failure 1 mksat
    assert_stderr_contains "mksat: big.exr: the summed-area table"
    assert_stderr_contains "sums pass the largest float"
    assert_stderr_contains "--type double"
    run "$TEXKIT_BIN/mksat" big.exr --type double -o sat.tif --verify
    assert_rc 0 "--type double"
    assert_stderr_contains "worst relative box-sum error 0 over"
}

run_shunit2
