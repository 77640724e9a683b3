#!/bin/sh
# bump2normal's own behaviour: neutrality, conventions, encodings, slopes
# against maketx, pipes into mkmip, --check.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/bump2normal"

stats() { oiiotool "$@" --printstats | sed -n "s/^ *Stats $STAT: *//p"; }

test_flat_map_is_exactly_neutral_in_8_bit() {
    oiiotool --pattern constant:color=0.37 32x32 1 -d uint8 -o flat.png
    run "$T" flat.png -o n.png
    assert_rc 0 "bump2normal"
    STAT=Min; assertEquals "128 128 255 (of 255)" "$(stats n.png)"
    STAT=Max; assertEquals "128 128 255 (of 255)" "$(stats n.png)"
}

test_conventions_set_the_sign_of_green() {
    # Height grows down the rows (falls toward the top): +green in OpenGL.
    oiiotool --pattern fill:top=0:bottom=1 64x64 1 -d float -o ramp.exr
    run "$T" ramp.exr -o gl.exr --scale 10
    assert_rc 0 "opengl"
    run "$T" ramp.exr -o dx.exr --scale 10 --convention directx
    assert_rc 0 "directx"
    g_gl=$(oiiotool gl.exr --crop 1x1+32+32 --printstats | sed -n 's/^ *Stats Avg: [^ ]* \([^ ]*\) .*/\1/p')
    g_dx=$(oiiotool dx.exr --crop 1x1+32+32 --printstats | sed -n 's/^ *Stats Avg: [^ ]* \([^ ]*\) .*/\1/p')
    assertTrue "opengl green $g_gl > 0" "awk 'BEGIN{exit !($g_gl > 0)}'"
    assertTrue "directx green $g_dx = -opengl" "awk 'BEGIN{exit !($g_dx == -$g_gl)}'"
}

test_encodings_and_data_types() {
    oiiotool --pattern noise:type=uniform:min=0:max=1 32x32 1 --blur 5x5 -d float -o h.exr
    run "$T" h.exr -o f.exr --scale 20
    assert_rc 0 "float"
    STAT=Min; min=$(stats f.exr | cut -d' ' -f1)
    assertTrue "float keeps negative x ($min)" "awk 'BEGIN{exit !($min < 0)}'"
    run "$T" h.exr -o u.exr --scale 20 --encoding unorm
    STAT=Min; min=$(stats u.exr | cut -d' ' -f1)
    assertTrue "unorm is positive ($min)" "awk 'BEGIN{exit !($min > 0)}'"
    run "$T" h.exr -o s.tif --scale 20 --encoding snorm -d uint8
    assert_rc 0 "snorm tif"
    assertTrue "int8 tiff" "iinfo s.tif | grep -q int8"
    run "$T" h.exr -o xy.exr --two-channel
    assertTrue "two channels" "iinfo xy.exr | grep -q '2 channel'"
    snapshot
    run "$T" h.exr -o bad.png --encoding float
    assert_clean_failure 2 bump2normal
    run "$T" h.exr -o bad.png --encoding snorm
    assert_clean_failure 2 bump2normal
    run "$T" h.exr -o bad.exr --kernel laplace
    assert_clean_failure 2 bump2normal
    run "$T" h.exr -o bad.exr --wrap black
    assert_clean_failure 2 bump2normal
    run "$T" h.exr -o bad.exr --channel a
    assert_clean_failure 2 bump2normal
}

test_slopes_equal_maketx_bumpslopes() {
    have maketx || startSkipping
    oiiotool --pattern noise:type=uniform:min=0:max=1 64x64 1 --blur 7x7 -d float -o h.exr
    maketx --bumpslopes h.exr -o mk.exr >/dev/null 2>&1
    oiiotool mk.exr --selectmip 0 -o mk0.exr
    run "$T" h.exr -o sl.exr --slopes --kernel sobel
    assert_rc 0 "--slopes"
    assertTrue "six channels" "iinfo sl.exr | grep -q '6 channel'"
    run idiff -fail 1e-5 mk0.exr sl.exr
    assert_rc 0 "slopes equal maketx's: $(cat "$CAP/out")"
}

test_pipe_into_mkmip_normal_map() {
    oiiotool --pattern noise:type=uniform:min=0:max=1 128x128 1 --blur 9x9 -d float -o h.exr
    "$T" h.exr -o - --scale 30 | "$TEXKIT_BIN/mkmip" --normal-map --variance-alpha - -o n.tx \
        2>"$CAP/err"
    assertEquals "pipeline succeeds: $(stderr_text)" 0 $?
    assertEquals "128x128 64x64 32x32 16x16 8x8 4x4 2x2 1x1" \
        "$(iinfo -v n.tx | sed -n 's/^ *MIP-map levels: //p')"
    # Level 3 vectors are unit length: |n|^2 averages to 1.
    oiiotool n.tx --selectmip 3 --ch R,G,B --dup --mul --chsum -o len2.exr
    STAT=Min; min=$(stats len2.exr); STAT=Max; max=$(stats len2.exr)
    assertTrue "unit vectors ($min .. $max)" \
        "awk 'BEGIN{exit !(${min% *} > 0.9999 && ${max% *} < 1.0001)}'"
}

test_check_reports_integrable_and_flipped_maps() {
    oiiotool --pattern noise:type=uniform:min=0:max=1 96x96 1 --blur 9x9 -d uint8 -o h.png
    "$T" h.png -o gl.png --scale 20
    "$T" h.png -o dx.png --scale 20 --convention directx
    run "$T" --check gl.png
    assert_rc 0 "--check"
    assertTrue "integrable: $(cat "$CAP/out")" "grep -q '^verdict integrable' '$CAP/out'"
    run "$T" --check dx.png
    assertTrue "flipped: $(cat "$CAP/out")" "grep -q '^verdict green-flipped' '$CAP/out'"
    run "$T" --check dx.png --convention directx
    assertTrue "directx map checked as directx" "grep -q '^verdict integrable' '$CAP/out'"
}

test_stdin_and_stdout() {
    oiiotool --pattern noise:type=uniform:min=0:max=1 32x32 1 -d uint8 -o h.png
    run "$T" h.png -o ref.png
    run_stdin h.png "$T" - -o from-stdin.png
    assert_rc 0 "stdin"
    run idiff -fail 0 ref.png from-stdin.png
    assert_rc 0 "same result from stdin"
    run "$T" h.png -o - --format png
    assert_rc 0 "stdout png"
    cp "$(stdout_file)" out.png
    run idiff -fail 0 ref.png out.png
    assert_rc 0 "same result on stdout"
}

test_slopes_take_no_two_channel_or_encoding() {
    make_color_exr h.exr 16 16
    snapshot
    run "$T" h.exr --slopes --two-channel -o s.exr
    assert_clean_failure 2 bump2normal
    run "$T" h.exr --slopes --encoding unorm -o s.exr
    assert_clean_failure 2 bump2normal
}

test_check_into_a_full_stdout_exits_1() {
    make_color_exr h.exr 16 16
    "$T" h.exr -o n.exr 2>/dev/null
    "$T" --check n.exr >/dev/full 2>"$CAP/err"
    assertEquals "--check >/dev/full" 1 $?
    assert_stderr_contains "cannot write standard output"
}

# A two-channel map holds exactly the three-channel map's x and y, in every
# format it can be written to (PNG's two channels are grey+alpha: neither
# may be divided by the other).
test_two_channel_maps_hold_the_three_channel_x_and_y() {
    oiiotool --pattern noise 64x64 1 -d uint8 -o h.png
    for ext in png tif exr; do
        run "$T" h.png -o "n3.$ext"
        assert_rc 0 "three channels to .$ext"
        run "$T" --two-channel h.png -o "n2.$ext"
        assert_rc 0 "two channels to .$ext"
        run oiiotool --iconfig oiio:UnassociatedAlpha 1 "n2.$ext" --chnames R,G \
            --iconfig oiio:UnassociatedAlpha 1 "n3.$ext" --ch R,G --diff
        assert_rc 0 "n2.$ext = the x and y of n3.$ext: $(cat "$CAP/out")"
    done
    # An independent reader: nvcompress's BC5 of the grey+alpha PNG keeps
    # x (grey) in its red channel, whose mean must be the map's.
    [ -x /usr/bin/nvcompress ] || fail "nvcompress missing: run scripts/install-deps.sh"
    nvcompress -bc5 -nocuda n2.png n2.dds >/dev/null 2>&1
    nvdecompress n2.dds >/dev/null 2>&1
    want=$(oiiotool n3.png --ch R --printstats | sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p')
    got=$(oiiotool n2.tga --ch R --printstats | sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p')
    assertTrue "BC5 red mean $got is the map's x mean $want" \
        "awk 'BEGIN { d = $got - $want; exit !(d < 1 && d > -1) }'"  # of 255
}

# The wrap a map was made with travels with it (wrapmodes), through a pipe
# into mkmip, which takes it unless told otherwise.
test_the_wrap_travels_through_the_pipe() {
    oiiotool --pattern noise:type=uniform:min=0:max=1 64x64 1 --blur 5x5 -d float -o h.exr
    "$T" --wrap periodic h.exr -o - 2>/dev/null | "$TEXKIT_BIN/mkmip" --normal-map - -o n.tx 2>"$CAP/err"
    assertTrue "mkmip took periodic: $(iinfo -v n.tx | grep wrapmodes)" \
        "iinfo -v n.tx | grep -q 'wrapmodes: \"periodic,periodic\"'"
    "$T" --wrap periodic h.exr -o - 2>/dev/null | "$TEXKIT_BIN/mkmip" --normal-map --wrap clamp - -o c.tx 2>/dev/null
    assertTrue "--wrap overrides it" "iinfo -v c.tx | grep -q 'wrapmodes: \"clamp,clamp\"'"
}

test_normal_convention_is_the_name_and_convention_its_alias() {
    oiiotool --pattern fill:top=0:bottom=1 64x64 1 -d float -o ramp.exr
    run "$T" ramp.exr -o a.exr --scale 10 --normal-convention dx
    assert_rc 0 "--normal-convention dx"
    "$T" ramp.exr -o b.exr --scale 10 --convention directx
    assertTrue "the same normals" "idiff -q -fail 0 a.exr b.exr"
    run "$T" ramp.exr -o c.exr --normal-convention sideways
    assert_rc 2 "an unknown convention"
    assert_stderr_contains "--normal-convention"
}

run_shunit2
