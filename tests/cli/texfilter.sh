#!/bin/sh
# texfilter's own behaviour: every filter and warp, the horizon, the
# statistics and comparison sheet, mksat tables, refusals.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/texfilter"
FILTERS="point bilinear box mip-nearest trilinear sat aniso ewa exact"
# The horizon scene in small: side edges meet at y = 32 of a 128^2 output.
HORIZON=52,50,76,50,0,128,128,128
# A mild perspective whose horizon (y = -88) is above the output.
NEAR=4,2,28,2,0,32,32,32

checker() {  # FILE SIZE SQUARE
    oiiotool --pattern "checker:width=$3:height=$3:color1=0,0,0:color2=1,1,1" "$2x$2" 3 \
        -d float -o "$1"
}
# minmax FILE: "MIN|MAX", oiiotool's per-channel Stats Min and Max lines.
minmax() {
    oiiotool "$1" --printstats 2>&1 | sed -n 's/^ *Stats M[a-z]*: *//p' | sed 's/ (float)//' \
        | head -2 | paste -sd'|'
}
pixel() {  # FILE X Y: the pixel's values
    oiiotool "$1" --cut "1x1+$2+$3" --printstats 2>&1 | sed -n 's/^ *Stats Max: *//p' | sed 's/ (float)//' | head -1
}

test_every_filter_renders_the_size_asked_with_coverage_alpha() {
    checker c.exr 64 8
    for f in $FILTERS; do
        run "$T" c.exr --quad $NEAR --size 48x32 --filter $f -o "o-$f.exr"
        assert_rc 0 "$f"
        assertTrue "$f: 48x32 RGBA ($(iinfo "o-$f.exr"))" \
            "iinfo 'o-$f.exr' | grep -q '48 x *32, 4 channel'"
    done
}

test_a_constant_texture_stays_constant_through_every_filter() {
    oiiotool --pattern constant:color=0.25,0.5,0.75 32x32 3 -d float -o k.exr
    for f in $FILTERS; do
        for w in periodic clamp mirror; do
            run "$T" k.exr --quad $NEAR --wrap $w --filter $f -o o.exr
            assert_rc 0 "$f $w"
            k="0.250000 0.500000 0.750000 1.000000"
            assertEquals "$f $w min and max" "$k|$k" "$(minmax o.exr)"
        done
    done
}

test_beyond_the_horizon_is_zero_with_alpha_zero() {
    checker c.exr 256 16
    for f in ewa exact; do
        run "$T" c.exr --quad $HORIZON --wrap periodic --size 128x128 --filter $f -o o.exr
        assert_rc 0 "$f"
        assertEquals "$f: sky" "0.000000 0.000000 0.000000 0.000000" "$(pixel o.exr 64 10)"
        assertEquals "$f: ground alpha" "1.000000" "$(pixel o.exr 64 100 | awk '{ print $4 }')"
    done
    # Pixels at the horizon see the tiled plane's mean, 0.5, in exact.
    v=$(pixel o.exr 64 32 | awk '{ print $1 }')
    assertEquals "exact at the horizon" "0.500000" "$v"
}

test_stats_rank_the_filters_against_exact() {
    checker c.exr 256 16
    psnr() {
        "$T" c.exr --quad $HORIZON --wrap periodic --size 96x96 --filter "$1" --stats \
            -o o.exr 2>&1 | sed -n 's/.* vs exact: RMSE .*, PSNR \(.*\) dB/\1/p'
    }
    p_point=$(psnr point)
    p_tri=$(psnr trilinear)
    p_ewa=$(psnr ewa)
    assertTrue "PSNR point $p_point < trilinear $p_tri < ewa $p_ewa" \
        "awk 'BEGIN { exit !($p_point + 5 < $p_tri && $p_tri + 3 < $p_ewa) }'"
    run "$T" c.exr --quad $HORIZON --size 64x64 --filter ewa --stats -o o.exr
    assert_rc 0 "--stats"
    assert_stderr_contains "texfilter: ewa: 64x64, "
    assert_stderr_contains "texfilter: exact (reference): "
    assert_stderr_contains "texfilter: ewa vs exact: RMSE "
    assertFalse "stdout empty" "[ -s '$CAP/out' ]"
}

test_compare_writes_result_reference_and_heat_map() {
    checker c.exr 64 8
    run "$T" c.exr --quad $NEAR --filter point --compare sheet.png --reference box -o o.exr
    assert_rc 0 "--compare"
    assertTrue "192x64 sheet ($(iinfo sheet.png))" "iinfo sheet.png | grep -q '192 x *64, 3 channel'"
    # The first third is the result itself (point filter, alpha 1 here).
    oiiotool sheet.png --cut 64x64+0+0 -o left.exr
    oiiotool o.exr --ch R,G,B -o rgb.exr
    assertTrue "left third is the result" "idiff -q -fail 0.004 left.exr rgb.exr"
}

test_a_mksat_table_gives_the_built_tables_result() {
    have_mksat=$TEXKIT_BIN/mksat
    make_color_exr c.exr 48 40
    "$have_mksat" c.exr -o sat.exr --type float
    run "$T" c.exr --quad $NEAR --filter sat --sat sat.exr -o from-file.exr
    assert_rc 0 "--sat"
    run "$T" c.exr --quad $NEAR --filter sat -o built.exr
    assertTrue "same result" "idiff -q -fail 1e-4 from-file.exr built.exr"
    oiiotool --pattern checker:width=8:height=8 48x40 3 -d float -o other.exr
    snapshot
    run "$T" other.exr --quad $NEAR --filter sat --sat sat.exr -o o.exr
    assert_clean_failure 1 texfilter
    assert_stderr_contains "texfilter: sat.exr: does not sum this texture"
}

test_mkmip_levels_are_used_as_they_are() {
    checker c.exr 128 8
    "$TEXKIT_BIN/mkmip" c.exr -o box.exr
    "$TEXKIT_BIN/mkmip" --filter lanczos3 c.exr -o lanczos.exr
    for t in c box lanczos; do
        run "$T" $t.exr --quad $HORIZON --wrap periodic --size 64x64 --filter trilinear -o "t-$t.exr"
        assert_rc 0 "$t"
    done
    # mkmip's box levels are the pyramid texfilter builds; lanczos3's are not.
    assertTrue "box levels give the same image" "idiff -q -fail 0 t-c.exr t-box.exr"
    assertFalse "lanczos3 levels are read" "idiff -q -fail 1e-3 t-c.exr t-lanczos.exr"
}

test_a_uint32_table_is_read_exactly() {
    oiiotool --pattern checker:width=8:height=8:color1=0.2,0.3,0.4:color2=0.7,0.6,0.5 48x40 3 \
        -d uint8 -o c.png
    "$TEXKIT_BIN/mksat" c.png -o sat.exr
    assertTrue "a uint32 table" "iinfo sat.exr | grep -q 'uint openexr'"
    run "$T" c.png --colorspace linear --quad $NEAR --filter sat --sat sat.exr -o from-file.exr
    assert_rc 0 "--sat uint32"
    run "$T" c.png --colorspace linear --quad $NEAR --filter sat -o built.exr
    assertTrue "the same result" "idiff -q -fail 1e-6 from-file.exr built.exr"
    # Without --colorspace linear the texture is filtered in linear light,
    # which is not what mksat summed: refused, saying what to do.
    snapshot
    run "$T" c.png --quad $NEAR --filter sat --sat sat.exr -o o.exr
    assert_clean_failure 1 texfilter
    assert_stderr_contains "--colorspace linear"
}

test_uvmap_gives_the_map_size_and_skips_empty_pixels() {
    checker c.exr 32 4
    # u, v and an alpha that is 0 in the left half.
    oiiotool --pattern fill:topleft=0,1:topright=1,1:bottomleft=0,0:bottomright=1,0 40x20 2 \
        --pattern checker:width=20:height=20:color1=0:color2=1 40x20 1 \
        --chappend --chnames u,v,A -d float -o uv2.exr
    run "$T" c.exr --uvmap uv2.exr --filter ewa -o o.exr
    assert_rc 0 "--uvmap"
    assertTrue "40x20" "iinfo o.exr | grep -q '40 x *20'"
    assertEquals "left half empty" "0.000000" "$(pixel o.exr 5 10 | awk '{ print $4 }')"
    assertEquals "right half seen" "1.000000" "$(pixel o.exr 30 10 | awk '{ print $4 }')"
    snapshot
    run "$T" c.exr --uvmap uv2.exr --size 10x10 -o o2.exr
    assert_clean_failure 2 texfilter
}

test_the_default_scene_and_stdout() {
    checker c.exr 64 8
    run "$T" c.exr --size 64x48 -o -
    assert_rc 0 "plane scene to stdout"
    cp "$(stdout_file)" s.exr
    assertTrue "an EXR on stdout" "iinfo s.exr | grep -q '64 x *48, 4 channel'"
    assertEquals "sky at the top" "0.000000 0.000000 0.000000 0.000000" "$(pixel s.exr 32 0)"
    assertEquals "ground at the bottom" "1.000000" "$(pixel s.exr 32 47 | awk '{ print $4 }')"
}

test_same_bytes_for_any_thread_count() {
    checker c.exr 128 8
    for f in ewa exact box; do
        "$T" c.exr --quad $HORIZON --wrap periodic --size 64x64 --filter $f --threads 1 -o o.exr
        mv o.exr a.exr
        "$T" c.exr --quad $HORIZON --wrap periodic --size 64x64 --filter $f --threads 2 -o o.exr
        assertTrue "$f: identical" "cmp -s a.exr o.exr"
    done
}

test_bad_arguments_exit_2() {
    checker c.exr 16 4
    snapshot
    for args in "--quad 1,2,3,4,5,6" "--quad 1,2,3,4,5,6,7,x" "--quad 0,0,1,1,2,2,3,3" \
        "--size 12x" "--size 0x5" "--filter nope" "--lod-convention gl" "--wrap sideways" \
        "--camera 1,2" "--camera 0.1,-60,30" "--quad $NEAR --camera 1,2,3" \
        "--filter ewa --sat c.exr" "--reference nope --stats" "--scene cube"; do
        # shellcheck disable=SC2086
        run "$T" c.exr $args -o o.exr
        assert_clean_failure 2 texfilter
    done
}

test_bad_inputs_exit_1_and_leave_nothing() {
    checker c.exr 16 4
    printf 'not an image\n' >text.exr
    snapshot
    run "$T" c.exr --uvmap missing.exr -o o.exr
    assert_clean_failure 1 texfilter
    assert_stderr_contains "texfilter: missing.exr: "
    run "$T" c.exr --filter sat --sat text.exr -o o.exr
    assert_clean_failure 1 texfilter
    assert_stderr_contains "texfilter: text.exr: "
    run "$T" c.exr --size 60000x60000 --max-memory 64M -o o.exr
    assert_clean_failure 2 texfilter  # an output over the budget, as in every tool
}

# No output may name an input or another output: exit 2, nothing touched.
test_outputs_naming_inputs_are_refused() {
    checker c.png 32 8
    oiiotool --pattern fill:topleft=0,0,0:topright=1,0,0:bottomleft=0,1,0:bottomright=1,1,0 \
        16x16 3 -d float --chnames u,v,w -o uv.exr
    "$TEXKIT_BIN/mksat" c.png -o t.sat.exr 2>/dev/null
    refused_untouched texfilter "$T" c.png --compare c.png -o r.exr
    refused_untouched texfilter "$T" c.png --compare r.exr -o r.exr
    refused_untouched texfilter "$T" c.png --uvmap uv.exr -o uv.exr
    refused_untouched texfilter "$T" c.png --filter sat --sat t.sat.exr -o t.sat.exr
}

# --compare and -o: both or neither.
test_compare_and_output_are_all_or_nothing() {
    checker c.png 32 8
    snapshot
    run "$T" c.png --size 16x16 --compare no/such/folder/cmp.png -o r.exr
    assert_clean_failure 1 texfilter
}

# UVs far outside the texture cost no more than UVs inside it; infinite
# ones are refused.
test_huge_uvs_are_bounded() {
    checker c.png 32 8
    oiiotool --pattern constant:color=1e30,1e30,0 32x32 3 -d float --chnames u,v,w -o far.exr
    oiiotool --pattern fill:topleft=0,0,0:topright=1e4,0,0:bottomleft=0,1e4,0:bottomright=1e4,1e4,0 \
        32x32 3 -d float --chnames u,v,w -o wide.exr
    for f in box exact sat; do
        for w in periodic clamp black mirror; do
            run timeout 60 "$T" c.png --uvmap far.exr --filter $f --wrap $w -o o.exr
            assert_rc 0 "UVs of 1e30, $f, $w"
        done
        run timeout 60 "$T" c.png --uvmap wide.exr --filter $f --wrap periodic -o o.exr
        assert_rc 0 "UVs x1e4, $f"
    done
    oiiotool --pattern constant:color=inf,0,0 8x8 3 -d float --chnames u,v,w -o inf.exr
    snapshot
    run "$T" c.png --uvmap inf.exr --fixnan black -o o.exr
    assert_rc 0 "--fixnan black turns inf to 0"
    rm -f o.exr
    run "$T" c.png --uvmap inf.exr -o o.exr
    assert_clean_failure 1 texfilter
}

test_quad_with_a_trailing_comma_is_refused() {
    checker c.png 32 8
    snapshot
    run "$T" c.png --quad 0,0,32,0,0,32,32,32, -o o.exr
    assert_clean_failure 2 texfilter
}

test_size_n_is_n_by_n() {
    checker c.exr 64 8
    run "$T" c.exr --quad $NEAR --size 40 -o o.exr
    assert_rc 0 "--size 40"
    assertTrue "40x40 ($(iinfo o.exr))" "iinfo o.exr | grep -q '40 x *40,'"
}

run_shunit2
