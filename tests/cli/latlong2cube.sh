#!/bin/sh
# latlong2cube (with cube2latlong to read its outputs back): every output
# layout gives the same lat-long back in both conventions, round trips,
# the envmap attribute, six-file faces, determinism.
. "$(dirname "$0")/lib.sh"
C2L="$TEXKIT_BIN/cube2latlong"
L2C="$TEXKIT_BIN/latlong2cube"

test_every_layout_gives_the_same_latlong_back() {
    make_latlong in.exr 128
    run "$L2C" in.exr -o ref.exr --size 32
    assert_rc 0 "vstrip"
    run "$C2L" ref.exr -o ref_ll.exr
    assert_rc 0 "back"
    for conv in openexr gl; do
        run "$L2C" in.exr -o ref_$conv.exr --size 32 --convention $conv
        "$C2L" ref_$conv.exr -o ref_ll_$conv.exr --convention $conv
        for layout in hstrip 3x2 hcross vcross; do
            run "$L2C" in.exr -o c_$layout.exr --size 32 --layout $layout --convention $conv
            assert_rc 0 "$layout $conv"
            run "$C2L" c_$layout.exr -o ll_$layout.exr --convention $conv
            assert_rc 0 "$layout $conv back (auto-detected)"
            assertTrue "$layout $conv: same lat-long as via vstrip" \
                "idiff -fail 0 -warn 0 ref_ll_$conv.exr ll_$layout.exr >/dev/null"
        done
    done
    # The conventions place faces differently: one's cube is not the other's.
    assertFalse "gl and openexr cubes differ" "idiff -fail 0.01 ref_openexr.exr ref_gl.exr >/dev/null"
}

test_round_trip_stays_close() {
    make_latlong in.exr 256
    "$L2C" in.exr -o c.exr && "$C2L" c.exr -o back.exr
    # Away from the pattern's own seams (the wrap column and the poles,
    # where its colours jump), the round trip keeps the map.
    oiiotool in.exr --crop 224x96+16+16 -o in_c.exr
    oiiotool back.exr --crop 224x96+16+16 -o back_c.exr
    e=$(rms in_c.exr back_c.exr)
    assertTrue "round-trip RMS $e" "awk 'BEGIN { exit !($e < 0.003) }'"
    assertTrue "2:1 output: $(iinfo back.exr)" "iinfo back.exr | grep -q '256 x  128'"
}

test_envmap_attribute_is_written_and_honoured() {
    make_latlong in.exr 64
    "$L2C" in.exr -o c.exr
    assertTrue "cube tagged" "exrheader c.exr | grep -q 'envmap.*cube'"
    "$C2L" c.exr -o ll.exr
    assertTrue "lat-long tagged" "exrheader ll.exr | grep -q 'envmap.*latitude-longitude'"
    "$L2C" in.exr -o h.exr --layout hcross
    assertFalse "crosses are not OpenEXR cube maps" "exrheader h.exr | grep -q envmap"
}

test_six_face_files() {
    make_latlong in.exr 64
    run "$L2C" in.exr -o 'face_%.exr' --size 16
    assert_rc 0 "six files"
    for f in +X -X +Y -Y +Z -Z; do
        assertTrue "face_$f.exr" "[ -s face_$f.exr ]"
    done
    "$L2C" in.exr -o strip.exr --size 16
    "$C2L" 'face_%.exr' -o a.exr
    "$C2L" strip.exr -o b.exr
    assertTrue "faces == strip" "idiff -fail 0 -warn 0 a.exr b.exr >/dev/null"
    rm face_-Z.exr
    snapshot
    run "$C2L" 'face_%.exr' -o x.exr
    assert_clean_failure 1 cube2latlong
    assert_stderr_contains "face_-Z.exr"
}

test_threads_do_not_change_bytes() {
    make_latlong in.exr 128
    "$L2C" in.exr -o a.exr --threads 1 && mv a.exr a1.exr
    "$L2C" in.exr -o a.exr --threads 2
    assertTrue "latlong2cube" "cmp -s a.exr a1.exr"
    "$C2L" a.exr -o c.exr --threads 1 && mv c.exr c1.exr
    "$C2L" a.exr -o c.exr --threads 2
    assertTrue "cube2latlong" "cmp -s c.exr c1.exr"
    # The kernel filters' bands of rows fall where the threads split them.
    for f in bicubic lanczos3; do
        "$L2C" in.exr -o k.exr --size 40 --filter $f --threads 1 && mv k.exr k1.exr
        "$L2C" in.exr -o k.exr --size 40 --filter $f --threads 2
        assertTrue "latlong2cube --filter $f" "cmp -s k.exr k1.exr"
        "$C2L" a.exr -o k.exr --width 100 --filter $f --threads 1 && mv k.exr k1.exr
        "$C2L" a.exr -o k.exr --width 100 --filter $f --threads 2
        assertTrue "cube2latlong --filter $f" "cmp -s k.exr k1.exr"
    done
}

test_six_face_outputs_naming_the_input_are_refused() {
    make_latlong ll.exr 64
    "$L2C" ll.exr -o 'sky_%.exr' 2>/dev/null
    cp sky_+X.exr in_+X.exr
    refused_untouched latlong2cube "$L2C" --input-layout angular 'sky_+X.exr' -o 'sky_%.exr'
}

# Six faces, all or none: a face that cannot be written leaves no other.
test_six_faces_are_all_or_nothing() {
    make_latlong ll.exr 64
    mkdir f
    mkdir 'f/c_-Y.exr'  # a folder where one face would go
    snapshot
    run "$L2C" ll.exr -o 'f/c_%.exr'
    assert_rc 1 "a face that cannot be written"
    assertEquals "no face written" "c_-Y.exr" "$(ls -A f)"
}

# The convention is recorded in the cube (texkit:convention) and honoured on
# reading: a gl cube reads back as gl without being told, in one file or six.
test_the_convention_travels_with_the_cube() {
    make_latlong ll.exr 128
    "$L2C" --convention gl ll.exr -o kg.exr 2>/dev/null
    "$L2C" --convention gl ll.exr -o 'kf_%.exr' 2>/dev/null
    assertTrue "recorded" "iinfo -v kg.exr | grep -q 'texkit:convention: \"gl\"'"
    "$C2L" --convention gl kg.exr -o told.exr 2>/dev/null
    for in in kg.exr 'kf_%.exr'; do
        run "$C2L" "$in" -o untold.exr
        assert_rc 0 "cube2latlong $in"
        assertTrue "$in without --convention reads as gl" "idiff -fail 0 told.exr untold.exr >/dev/null"
    done
    "$C2L" --convention openexr kg.exr -o forced.exr 2>/dev/null
    assertFalse "--convention still overrides it" "idiff -fail 0.001 told.exr forced.exr >/dev/null"
    "$TEXKIT_BIN/diffuse-convolve" kg.exr -o d_untold.exr 2>/dev/null
    "$TEXKIT_BIN/diffuse-convolve" --convention gl kg.exr -o d_told.exr 2>/dev/null
    assertTrue "diffuse-convolve honours it too" "idiff -fail 0 d_told.exr d_untold.exr >/dev/null"
}

# same A B: the images agree to 1e-5 (rotated lookups round in the last bit).
same() { oiiotool "$1" "$2" --fail 1e-5 --diff >/dev/null 2>&1; }

test_rotate_90_permutes_the_faces_and_exposure_doubles() {
    oiiotool --pattern checker:width=8:height=8:color1=1,0.2,0.1:color2=0.1,0.5,1 64x32 3 \
        --pattern fill:top=2,1,0:bottom=0,1,2 64x32 3 --add -d float -o in.exr
    "$L2C" in.exr --size 16 -o 'a_%.exr'
    run "$L2C" in.exr --size 16 --rotate 90 -o 'r_%.exr'
    assert_rc 0 "--rotate 90"
    # +Z turns to +X, +X to -Z, -Z to -X, -X to +Z; the top face turns in
    # its plane (a quarter turn clockwise as the file shows it).
    assertTrue "+X <- +Z" "same r_+X.exr a_+Z.exr"
    assertTrue "-Z <- +X" "same r_-Z.exr a_+X.exr"
    assertTrue "-X <- -Z" "same r_-X.exr a_-Z.exr"
    assertTrue "+Z <- -X" "same r_+Z.exr a_-X.exr"
    oiiotool a_+Y.exr --rotate90 -o top.exr
    assertTrue "+Y turned in its plane" "same r_+Y.exr top.exr"
    assertFalse "and not left as it was" "same r_+Y.exr a_+Y.exr"
    # 360 is no turn; -90 undoes 90.
    "$L2C" in.exr --size 16 --rotate 360 -o 'f_%.exr'
    assertTrue "360" "same f_+Z.exr a_+Z.exr && same f_-Y.exr a_-Y.exr"
    "$L2C" in.exr --size 16 --rotate -90 -o 'm_%.exr'
    assertTrue "-90: +Z <- +X" "same m_+Z.exr a_+X.exr"
    run "$L2C" in.exr --size 16 --exposure 1 -o e1.exr
    assert_rc 0 "--exposure 1"
    "$L2C" in.exr --size 16 -o e0.exr
    oiiotool e0.exr --mulc 2 -o twice.exr
    assertTrue "+1 EV doubles every texel, exactly" "oiiotool e1.exr twice.exr --fail 0 --diff >/dev/null"
    refused_untouched latlong2cube "$L2C" in.exr --exposure 100 -o x.exr
    refused_untouched latlong2cube "$L2C" in.exr --rotate north -o x.exr
}

test_face_names_users_meet() {
    make_latlong in.exr 64
    "$L2C" in.exr --size 8 -o 'a_%.exr'
    "$C2L" 'a_%.exr' -o back.exr
    for n in px posx right; do
        mkdir -p $n && run "$L2C" in.exr --size 8 --face-names $n -o "$n/f_%.exr"
        assert_rc 0 "--face-names $n"
        assertEquals "$n: six files" "6" "$(ls $n | wc -l)"
        # Read back without naming them: the six files are found.
        run "$C2L" "$n/f_%.exr" -o "$n.exr"
        assert_rc 0 "read $n back"
        assertTrue "$n: the same faces" "oiiotool $n.exr back.exr --fail 0 --diff >/dev/null"
    done
    assertTrue "px nx py ny pz nz" "[ -f px/f_px.exr ] && [ -f px/f_nz.exr ]"
    assertTrue "posx ... negz" "[ -f posx/f_posx.exr ] && [ -f posx/f_negz.exr ]"
    assertTrue "right ... back" "[ -f right/f_right.exr ] && [ -f right/f_back.exr ] && [ -f right/f_top.exr ]"
    assertTrue "+Z is front" "oiiotool right/f_front.exr a_+Z.exr --fail 0 --diff >/dev/null"
    refused_untouched latlong2cube "$L2C" in.exr --face-names north -o 'x_%.exr'
}

test_a_latlong_becomes_a_light_probe() {
    oiiotool --pattern constant:color=0.7,0.5,0.3 64x32 3 -d float -o c.exr
    # A smooth map, periodic in longitude (a mirror ball squeezes everything
    # behind it into its rim).
    oiiotool --pattern "fill:top=0.9,0.1,0.2:bottom=0.2,0.3,0.9" 128x64 3 -d float -o s.exr
    for p in mirrorball angular; do
        run "$L2C" c.exr --layout $p -o c_$p.exr
        assert_rc 0 "--layout $p"
        assertTrue "$p: input width / 2" "iinfo c_$p.exr | grep -q '32 x *32'"
        lo=$(oiiotool c_$p.exr --printstats | sed -n 's/^ *Stats Min: *\([^ ]*\).*/\1/p')
        hi=$(oiiotool c_$p.exr --printstats | sed -n 's/^ *Stats Max: *\([^ ]*\).*/\1/p')
        assertTrue "$p: a constant stays constant, rim and all ($lo..$hi)" \
            "[ $lo = 0.700000 ] && [ $hi = 0.700000 ]"
        "$L2C" s.exr --layout $p --size 256 -o s_$p.exr
        "$C2L" --input-layout $p s_$p.exr --width 128 -o back_$p.exr
        e=$(oiiotool back_$p.exr s.exr --diff 2>&1 | sed -n 's/^ *RMS error = *//p')
        assertTrue "$p: the round trip's RMS $e" \
            "awk -v e=$e 'BEGIN { exit !(e < 2e-3) }'"
    done
}

# Sums of texels near the largest float are kept in doubles: a constant
# 3.4e38 stays 3.4e38 (it became Inf, then the largest float, through a
# probe's float sums), and +-3.4e38 side by side stays finite.
test_texels_near_the_largest_float_stay_what_they_are() {
    oiiotool --pattern constant:color=3.4e38,3.4e38,3.4e38 64x32 3 -d float -o max.exr
    make_huge_exr spike.exr 64 32
    for p in mirrorball angular vstrip; do
        for f in area bilinear lanczos3; do
            run "$L2C" max.exr --layout $p --filter $f --size 5 -o max_$p.exr
            assert_rc 0 "$p $f"
            range=$(oiiotool --stats max_$p.exr | sed -n 's/^ *Stats \(Min\|Max\): *\([^ ]*\).*/\2/p' |
                tr '\n' ' ')
            assertTrue "$p $f: a constant 3.4e38 stays within 1e-5 of itself ($range)" \
                "echo $range | awk '{ for (i = 1; i <= NF; ++i) if (\$i / 3.4e38 - 1 > 1e-5 || 1 - \$i / 3.4e38 > 1e-5) exit 1 }'"
            run "$L2C" spike.exr --layout $p --filter $f --size 5 -o spike_$p.exr
            assert_rc 0 "$p $f: +-3.4e38"
            assertEquals "$p $f: NaN/Inf from +-3.4e38" 0 "$(nonfinite_count spike_$p.exr)"
        done
    done
    "$L2C" max.exr --size 4 -o cube.exr
    run "$C2L" cube.exr --width 16 -o back.exr
    assertEquals "the cube back to a lat-long: NaN/Inf" 0 "$(nonfinite_count back.exr)"
}

# -v says things in the order they happen: what is resampled, then what
# is written (the "input layout" line came after "wrote").
test_verbose_lines_come_in_order() {
    make_latlong ll.exr 64
    run "$L2C" ll.exr -o c.exr -v
    order=$(stderr_text | sed -n 's/^latlong2cube: \(reading\|input layout\|wrote\).*/\1/p' | tr '\n' ,)
    assertEquals "order of -v lines" "reading,input layout,wrote," "$order"
    run "$C2L" c.exr -o back.exr -v
    order=$(stderr_text | sed -n 's/^cube2latlong: \(reading\|input layout\|wrote\).*/\1/p' | tr '\n' ,)
    assertEquals "cube2latlong's order" "reading,input layout,wrote," "$order"
}

test_size_takes_n_or_nxn_and_wants_a_square() {
    make_latlong in.exr 64
    run "$L2C" in.exr --size 16 -o a.exr
    assert_rc 0 "--size 16"
    run "$L2C" in.exr --size 16x16 -o b.exr
    assert_rc 0 "--size 16x16"
    assertTrue "the same cube" "idiff -q -fail 0 a.exr b.exr"
    run "$L2C" in.exr --size 16x8 -o c.exr
    assert_rc 2 "not square"
    assert_stderr_contains "square"
    assertTrue "nothing written" "[ ! -e c.exr ]"
}

run_shunit2
