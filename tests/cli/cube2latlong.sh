#!/bin/sh
# cube2latlong: pipes, refusals naming the sizes that work, probes, and
# (when present) OpenEXR's own cube/lat-long pairs and exrenvmap's round
# trip as the bar to beat.
. "$(dirname "$0")/lib.sh"
C2L="$TEXKIT_BIN/cube2latlong"
L2C="$TEXKIT_BIN/latlong2cube"
DATA="${TEXKIT_SOURCE:?}/../shared/data/openexr-images"

test_pipes_give_the_same_pixels_as_files() {
    make_latlong in.exr 64
    "$L2C" in.exr -o c.exr && "$C2L" c.exr -o file.exr
    "$L2C" in.exr -o - | "$C2L" - -o - >pipe.exr
    assertTrue "pipe == files" "idiff -fail 0 -warn 0 file.exr pipe.exr >/dev/null"
}

test_wrong_sizes_are_refused_with_sizes_that_work() {
    make_color_exr odd.exr 50 30
    make_color_exr sq.exr 32 32
    snapshot
    run "$C2L" odd.exr -o out.exr
    assert_clean_failure 1 cube2latlong
    assert_stderr_contains "cube2latlong: odd.exr: image is 50x30"
    assert_stderr_contains "60x30"
    run "$C2L" sq.exr -o out.exr
    assert_clean_failure 1 cube2latlong
    assert_stderr_contains "--input-layout angular"
    run "$C2L" sq.exr -o out.exr --layout vcross
    assert_clean_failure 1 cube2latlong
    assert_stderr_contains "3x4"
    run "$L2C" odd.exr -o out.exr --input-layout latlong
    assert_clean_failure 1 latlong2cube
    assert_stderr_contains "twice as wide"
    run "$L2C" sq.exr -o out.exr --layout latlong
    assert_clean_failure 2 latlong2cube
    # Outputs are checked against the memory budget before allocation.
    make_color_exr ll.exr 64 32
    snapshot
    run "$L2C" ll.exr -o out.exr --size 32768
    assert_clean_failure 2 latlong2cube
    assert_stderr_contains "memory budget"
    run "$C2L" ll.exr -o out.exr --width 65536
    assert_clean_failure 2 cube2latlong
}

test_constant_probes_stay_constant() {
    oiiotool --pattern constant:color=0.5,0.25,0.125 64x64 3 -d float -o probe.exr
    for p in angular mirrorball; do
        run "$C2L" probe.exr -o ll.exr --layout $p --width 64
        assert_rc 0 "$p"
        v=$(oiiotool ll.exr --printstats | sed -n 's/^ *Stats \(Min\|Max\): *//p' | tr '\n' ' ')
        assertEquals "$p constant stays constant" \
            "0.500000 0.250000 0.125000 (float) 0.500000 0.250000 0.125000 (float) " "$v"
    done
}

test_openexr_pairs_match_as_well_as_exrenvmap() {
    [ -d "$DATA" ] && have exrenvmap || startSkipping
    for scene in Orientation WavyLines KernerEnv; do
        "$C2L" "$DATA/${scene}Cube.exr" -o t.exr --width 1024
        exrenvmap -ci -l -w 1024 "$DATA/${scene}Cube.exr" e.exr >/dev/null
        ours=$(rms "$DATA/${scene}LatLong.exr" t.exr)
        theirs=$(rms "$DATA/${scene}LatLong.exr" e.exr)
        assertTrue "$scene: texkit $ours vs exrenvmap $theirs" \
            "awk 'BEGIN { exit !($ours <= 1.25 * $theirs) }'"
        # Round trip lat-long -> cube -> lat-long: no worse than exrenvmap's.
        "$L2C" "$DATA/${scene}LatLong.exr" -o c.exr && "$C2L" c.exr -o back.exr
        exrenvmap -li -c -w 256 "$DATA/${scene}LatLong.exr" ec.exr >/dev/null
        exrenvmap -ci -l -w 1024 ec.exr eback.exr >/dev/null
        ours=$(rms "$DATA/${scene}LatLong.exr" back.exr)
        theirs=$(rms "$DATA/${scene}LatLong.exr" eback.exr)
        assertTrue "$scene round trip: texkit $ours vs exrenvmap $theirs" \
            "awk 'BEGIN { exit !($ours <= $theirs) }'"
    done
}

test_sharp_filters_beat_exrenvmaps_round_trip_by_a_decibel() {
    [ -d "$DATA" ] && have exrenvmap || startSkipping
    # Kerner's 1024x512 lat-long -> 512^2 cube -> lat-long, RMS on x/(1+x):
    # 1 dB closer to the original is an RMS 10^(-1/20) = 0.891 times.
    LL="$DATA/KernerEnvLatLong.exr"
    exrenvmap -li -c -w 512 "$LL" ec.exr >/dev/null
    exrenvmap -ci -l -w 1024 ec.exr eback.exr >/dev/null
    theirs=$(rms "$LL" eback.exr)
    "$L2C" "$LL" -o c.exr --size 512 && "$C2L" c.exr -o back.exr --width 1024
    area=$(rms "$LL" back.exr)
    for f in bicubic lanczos3; do
        run "$L2C" "$LL" -o c.exr --size 512 --filter $f
        assert_rc 0 "$f to cube"
        run "$C2L" c.exr -o back.exr --width 1024 --filter $f
        assert_rc 0 "$f back"
        ours=$(rms "$LL" back.exr)
        assertTrue "$f round trip: texkit $ours vs exrenvmap $theirs (area $area)" \
            "awk 'BEGIN { exit !($ours <= 0.891 * $theirs && $ours < $area) }'"
    done
}

test_sharp_filters_do_not_ring_next_to_a_sun() {
    # A 4x4 sun of 1000 in a sky of 1, there and back through a cube with
    # each kernel: nothing under 5% below the sky nor over 5% above the sun.
    oiiotool --pattern constant:color=1,1,1 256x128 3 \
        --fill:color=1000,1000,1000 4x4+100+40 -d float -o sun.exr
    for f in bilinear bicubic lanczos3; do
        "$L2C" sun.exr -o c.exr --size 96 --filter $f && "$C2L" c.exr -o back.exr --filter $f
        lo=$(oiiotool back.exr --printstats | sed -n 's/^ *Stats Min: *//p' | awk '{ print $1 }')
        hi=$(oiiotool back.exr --printstats | sed -n 's/^ *Stats Max: *//p' | awk '{ print $1 }')
        assertTrue "$f: min $lo max $hi" "awk 'BEGIN { exit !($lo >= 0.95 && $hi <= 1050 && $hi > 100) }'"
    done
    refused_untouched cube2latlong "$C2L" c.exr -o x.exr --filter sinc
    assert_stderr_contains "lanczos3"
}

test_an_output_naming_an_input_face_is_refused() {
    make_latlong ll.exr 64
    "$L2C" ll.exr -o 'f_%.exr' 2>/dev/null
    refused_untouched cube2latlong "$C2L" 'f_%.exr' -o f_+X.exr
    refused_untouched cube2latlong "$C2L" 'f_%.exr' -o f_-Z.exr
}

# A message that names an option must name one that works: run what the
# square-input message suggests, in every tool that reads a probe.
test_the_square_input_message_suggests_what_works() {
    oiiotool --pattern constant:color=0.5,0.5,0.5 32x32 3 -d float -o sq.exr
    for tool in cube2latlong latlong2cube diffuse-convolve; do
        run "$TEXKIT_BIN/$tool" sq.exr -o out.exr
        assert_rc 1 "$tool on a square input"
        hint=$(sed -n 's/.*say which with \(--[a-z-]*\) angular.*/\1/p' "$CAP/err")
        assertNotEquals "$tool says which option" "" "$hint"
        run "$TEXKIT_BIN/$tool" sq.exr $hint angular -o out.exr
        assert_rc 0 "$tool $hint angular"
    done
    run "$C2L" --layout angular sq.exr -o out.exr
    assert_rc 0 "cube2latlong keeps --layout"
}

test_rotate_90_shifts_a_latlong_by_a_quarter() {
    # gl lat-longs have texel-centred columns: a quarter turn moves every
    # column by W/4 (the centre, +Z, to +X at a quarter of the width).
    oiiotool --pattern checker:width=8:height=8:color1=1,0.2,0.1:color2=0.1,0.5,1 64x32 3 \
        --pattern fill:top=2,1,0:bottom=0,1,2 64x32 3 --add -d float -o in.exr
    run "$C2L" --convention gl --input-layout latlong --rotate 90 in.exr -o r.exr
    assert_rc 0 "--rotate 90"
    oiiotool r.exr --cut 48x32+0+0 -o r_left.exr
    oiiotool in.exr --cut 48x32+16+0 -o in_right.exr
    oiiotool r.exr --cut 16x32+48+0 -o r_right.exr
    oiiotool in.exr --cut 16x32+0+0 -o in_left.exr
    assertTrue "columns 16.. to 0.." "oiiotool r_left.exr in_right.exr --fail 1e-5 --diff >/dev/null"
    assertTrue "and round the seam" "oiiotool r_right.exr in_left.exr --fail 1e-5 --diff >/dev/null"
}

run_shunit2
