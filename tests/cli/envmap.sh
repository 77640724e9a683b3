#!/bin/sh
# cube2latlong and latlong2cube together: every layout gives the same
# lat-long back, auto-detection, the envmap attribute, pipes, six-file
# faces, refusals naming the sizes that work, and (when present) OpenEXR's
# own cube/lat-long pairs and exrenvmap's round trip as the bar to beat.
. "$(dirname "$0")/lib.sh"
C2L="$TEXKIT_BIN/cube2latlong"
L2C="$TEXKIT_BIN/latlong2cube"
DATA="${TEXKIT_SOURCE:?}/../shared/data/openexr-images"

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

test_pipes_give_the_same_pixels_as_files() {
    make_latlong in.exr 64
    "$L2C" in.exr -o c.exr && "$C2L" c.exr -o file.exr
    "$L2C" in.exr -o - | "$C2L" - -o - >pipe.exr
    assertTrue "pipe == files" "idiff -fail 0 -warn 0 file.exr pipe.exr >/dev/null"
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
    assert_stderr_contains "--layout angular"
    run "$C2L" sq.exr -o out.exr --layout vcross
    assert_clean_failure 1 cube2latlong
    assert_stderr_contains "3x4"
    run "$L2C" odd.exr -o out.exr --input-layout latlong
    assert_clean_failure 1 latlong2cube
    assert_stderr_contains "twice as wide"
    run "$L2C" sq.exr -o out.exr --layout angular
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

test_threads_do_not_change_bytes() {
    make_latlong in.exr 128
    "$L2C" in.exr -o a.exr --threads 1 && mv a.exr a1.exr
    "$L2C" in.exr -o a.exr --threads 2
    assertTrue "latlong2cube" "cmp -s a.exr a1.exr"
    "$C2L" a.exr -o c.exr --threads 1 && mv c.exr c1.exr
    "$C2L" a.exr -o c.exr --threads 2
    assertTrue "cube2latlong" "cmp -s c.exr c1.exr"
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

run_shunit2
