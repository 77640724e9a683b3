#!/bin/sh
# texrender's own behaviour: the plane is texfilter's scene, a mirror ball
# is the environment's probe, a white furnace stays white, Blinn's bump is
# the displaced surface's normal on a plane, solid textures are
# band-limited, the same bytes for any thread count, refusals.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/texrender"
FILTERS="point bilinear box mip-nearest trilinear sat aniso ewa exact"

pixel() {  # FILE X Y: the pixel's values
    oiiotool "$1" --cut "1x1+$2+$3" --printstats 2>&1 | sed -n 's/^ *Stats Max: *//p' | sed 's/ (float)//' | head -1
}
# minmax FILE: "MIN|MAX" of the first channel.
minmax() {
    oiiotool "$1" --printstats 2>&1 | sed -n 's/^ *Stats M[a-z]*: *//p' | awk '{ print $1 }' \
        | head -2 | paste -sd'|'
}
# An environment with detail everywhere: smooth corner colours plus a
# checker of 16-texel squares and a bright sun.
detailed_latlong() {  # FILE
    make_latlong smooth.exr 256
    oiiotool --pattern constant:color=40,38,30 5x5 3 smooth.exr \
        --pattern checker:width=16:height=16:color1=0,0,0:color2=0.6,0.5,0.4 256x128 3 --add \
        --paste +170+30 -d float -o "$1"
}

test_a_plane_renders_exactly_as_texfilters_scene_plane() {
    oiiotool --pattern checker:width=8:height=8:color1=0.05,0.1,0.2:color2=1,0.9,0.8 128x96 3 \
        -d float -o c.exr
    # texfilter's default camera: 0.1 above the ground, 20 degrees down, 60
    # degrees wide, looking along -Z in texrender's frame.
    for f in $FILTERS; do
        run "$T" c.exr --object plane --filter $f --size 160x120 -o r.exr
        assert_rc 0 "texrender $f"
        run "$TEXKIT_BIN/texfilter" c.exr --filter $f --size 160x120 -o t.exr
        assert_rc 0 "texfilter $f"
        idiff -q -fail 1e-6 -failpercent 0 r.exr t.exr >/dev/null 2>&1
        assertTrue "$f: texrender's plane is texfilter's ($(idiff r.exr t.exr 2>&1 | grep -i 'max error'))" $?
    done
    # --albedo is the same as the input.
    run "$T" --albedo c.exr --object plane --filter exact --size 160x120 -o r.exr
    idiff -q -fail 1e-6 -failpercent 0 r.exr t.exr >/dev/null 2>&1
    assertTrue "--albedo" $?
    # The same camera given by hand.
    run "$T" c.exr --object plane --camera 0,0.1,0,0,-0.2420201433,-0.9396926208,60 \
        --size 160x120 -o r.exr
    run "$TEXKIT_BIN/texfilter" c.exr --size 160x120 -o t.exr
    idiff -q -fail 1e-5 r.exr t.exr >/dev/null 2>&1
    assertTrue "the camera given by hand" $?
}

test_camera_numbers_are_checked() {
    oiiotool --pattern constant:color=0.5,0.5,0.5 8x8 3 -d float -o k.exr
    snapshot
    for cam in "0,0,0,0,0,0,40" "0,0,4,0,0,0,180" "0,0,4,0,0,0" "0,0,4,0,0,0,abc" "sideways"; do
        run "$T" k.exr --camera "$cam" -o o.exr
        assert_clean_failure 2 texrender
    done
    run "$T" k.exr --object plane --camera orthographic -o o.exr
    assert_clean_failure 2 texrender
    assert_stderr_contains "edge-on"
    run "$T" k.exr --object plane --camera 0,0,0,0,0,-1,60 -o o.exr
    assert_clean_failure 2 texrender
    assert_stderr_contains "edge-on"
    # An environment whose layout the file does not tell: the message
    # names texrender's option.
    run "$T" k.exr --env k.exr -o o.exr
    assert_clean_failure 1 texrender
    assert_stderr_contains "--env-layout"
}

test_a_mirror_sphere_is_the_environments_mirror_ball() {
    detailed_latlong env.exr
    # Seen orthographically along -Z, filling the frame: a mirror ball.
    run "$T" --camera orthographic --kd 0 --ks 1 --env env.exr --size 256x256 -o ball.exr
    assert_rc 0 "mirror ball"
    # Against latlong2cube's own probe of the same map, inside the disc
    # (the mask: the white sphere's coverage, unlit).
    run "$TEXKIT_BIN/latlong2cube" env.exr --layout mirrorball --size 256 -o probe.exr
    assert_rc 0 "latlong2cube mirrorball"
    run "$T" --solid noise --camera orthographic --size 256x256 -o mask.exr
    oiiotool mask.exr --ch A,A,A --chnames R,G,B -o mask3.exr
    oiiotool ball.exr --ch R,G,B mask3.exr --mul -o a.exr
    oiiotool probe.exr --ch R,G,B mask3.exr --mul -o b.exr
    e=$(rms a.exr b.exr)
    assertTrue "ball vs latlong2cube's probe: RMS $e" "awk 'BEGIN { exit !($e < 0.01) }'"
    # Unwrapped, it gives the environment back as closely as latlong2cube's
    # probe does (a mirror ball squeezes the back into its rim: neither is
    # exact there).
    run "$TEXKIT_BIN/cube2latlong" ball.exr --input-layout mirrorball --width 128 -o back.exr
    assert_rc 0 "unwrap"
    run "$TEXKIT_BIN/cube2latlong" probe.exr --input-layout mirrorball --width 128 -o pback.exr
    run "$TEXKIT_BIN/cube2latlong" env.exr --input-layout latlong --width 128 -o ref.exr
    e=$(rms back.exr ref.exr)
    p=$(rms pback.exr ref.exr)
    assertTrue "unwrapped ball vs the environment: RMS $e, the probe's $p" \
        "awk 'BEGIN { exit !($e < 1.2 * $p && $e < 0.05) }'"
    # And a mirror ball of a rotated environment is not that one (the test
    # can tell).
    run "$T" --camera orthographic --kd 0 --ks 1 --env env.exr --rotate 90 --size 256x256 -o turned.exr
    oiiotool turned.exr --ch R,G,B mask3.exr --mul -o c.exr
    e=$(rms c.exr b.exr)
    assertTrue "a turned environment differs: RMS $e" "awk 'BEGIN { exit !($e > 0.03) }'"
}

test_a_ball_lit_by_maps_is_diffuse_convolves_shaded_ball() {
    # diffuse-convolve --shade sphere computes I = kd D(N) + ks S(R) on an
    # orthographic sphere from its own maps; texrender's orthographic ball
    # makes the same maps on the fly (exact irradiance, GGX within 1%).
    detailed_latlong env.exr
    run "$TEXKIT_BIN/diffuse-convolve" --shade sphere --shade-size 96 --ggx 0.3 --kd 0.6 --ks 0.4 \
        -d float env.exr -o dc.exr
    assert_rc 0 "diffuse-convolve --shade"
    run "$T" --env env.exr --camera orthographic --kd 0.6 --ks 0.4 --roughness 0.3 --size 96x96 \
        -o tr.exr
    assert_rc 0 "texrender --roughness"
    run "$T" --solid noise --camera orthographic --size 96x96 -o mask.exr
    oiiotool mask.exr --ch A,A,A --chnames R,G,B -o mask3.exr
    oiiotool dc.exr --ch R,G,B mask3.exr --mul -o a.exr
    oiiotool tr.exr --ch R,G,B mask3.exr --mul -o b.exr
    e=$(rms a.exr b.exr)
    assertTrue "texrender's ball vs diffuse-convolve's: RMS $e" "awk 'BEGIN { exit !($e < 0.004) }'"
}

test_white_furnace_stays_white() {
    oiiotool --pattern constant:color=1,1,1 128x64 3 -d float -o white.exr
    for o in sphere torus cube teapot; do
        run "$T" --object $o --env white.exr --kd 1 --ks 0 --size 64x64 --samples 2 -o f.exr
        assert_rc 0 "$o"
        assertTrue "$o in a white furnace: $(minmax f.exr)" \
            "minmax f.exr | awk -F'|' '{ exit !(\$1 > 0.998 && \$2 < 1.002) }'"
    done
    # A mirror in it too, and a GGX lobe, kd + ks = 1.
    run "$T" --object torus --env white.exr --kd 0.5 --ks 0.5 --size 64x64 -o f.exr
    assertTrue "half diffuse, half mirror: $(minmax f.exr)" \
        "minmax f.exr | awk -F'|' '{ exit !(\$1 > 0.998 && \$2 < 1.002) }'"
    run "$T" --object teapot --env white.exr --kd 0.5 --ks 0.5 --roughness 0.4 --size 64x64 -o f.exr
    assertTrue "half diffuse, half GGX: $(minmax f.exr)" \
        "minmax f.exr | awk -F'|' '{ exit !(\$1 > 0.998 && \$2 < 1.002) }'"
}

test_bump_on_a_plane_is_the_displaced_planes_normal() {
    # h rises by 1/63 a texel across 64 texels: with --bump-scale K the
    # surface y = K h has slope k = K 64/63 along +X, normal (-k, 1, 0)/|.|.
    oiiotool --pattern fill:left=0:right=1 64x64 1 -d float -o ramp.exr
    for K in 0.25 0.5 1; do
        k=$(awk -v K=$K 'BEGIN { print K * 64 / 63 }')
        run "$T" --object plane --camera 0,1,0,0,0,0,30 --bump ramp.exr --bump-scale $K \
            --light 0,1,0 --wrap clamp --size 64x64 -o up.exr
        assert_rc 0 "bump $K"
        run "$T" --object plane --camera 0,1,0,0,0,0,30 --bump ramp.exr --bump-scale $K \
            --light -1,1,0 --wrap clamp --size 64x64 -o slant.exr
        a=$(pixel up.exr 32 32 | awk '{ print $1 }')
        b=$(pixel slant.exr 32 32 | awk '{ print $1 }')
        assertTrue "K $K: N.up $a = 1/sqrt(1+k^2)" \
            "awk -v a=$a -v k=$k 'BEGIN { e = a - 1 / sqrt(1 + k * k); exit !(e < 1e-5 && e > -1e-5) }'"
        assertTrue "K $K: N.(-1,1,0)/sqrt2 $b" \
            "awk -v b=$b -v k=$k 'BEGIN { e = b - (1 + k) / sqrt(2 * (1 + k * k)); exit !(e < 1e-5 && e > -1e-5) }'"
    done
}

test_a_normal_map_from_bump2normal_shades_as_the_bump() {
    # A smooth height field: the normals bump2normal derives from it and the
    # ones texrender's bump derives give the same shading. The plane is one
    # unit across, 256 texels: a height of 8/256 unit is eight texels,
    # bump2normal's --scale 8. Float normals (bump2normal's float encoding)
    # and 8-bit ones (n/2 + 1/2). Clamped at the borders as bump2normal's
    # differences are (the height field does not tile).
    oiiotool --pattern noise:type=gaussian:mean=0.5:stddev=0.2:seed=3 32x32 1 -d float \
        --resize 256x256 -o h.exr
    run "$T" --object plane --camera 0,1,0,0,0,0,30 --bump h.exr --bump-scale 0.03125 \
        --light 0.3,1,0.2 --size 128x128 --filter bilinear --wrap clamp -o bump.exr
    assert_rc 0 "bump"
    run "$TEXKIT_BIN/bump2normal" h.exr --scale 8 -d float -o n.exr
    assert_rc 0 "bump2normal"
    run "$TEXKIT_BIN/bump2normal" h.exr --scale 8 -o n.png
    assert_rc 0 "bump2normal png"
    run "$T" --object plane --camera 0,1,0,0,0,0,30 --normal-map n.exr \
        --light 0.3,1,0.2 --size 128x128 --filter bilinear --wrap clamp -o nmap.exr
    assert_rc 0 "normal map"
    run "$T" --object plane --camera 0,1,0,0,0,0,30 --normal-map n.png \
        --light 0.3,1,0.2 --size 128x128 --filter bilinear --wrap clamp -o nmap8.exr
    assert_rc 0 "8-bit normal map"
    e=$(rms bump.exr nmap.exr)
    e8=$(rms bump.exr nmap8.exr)
    run "$T" --object plane --camera 0,1,0,0,0,0,30 --light 0.3,1,0.2 --size 128x128 \
        -o flatlit.exr
    g=$(rms bump.exr flatlit.exr)
    assertTrue "bump vs normal map RMS $e (8-bit $e8), a tenth of bump vs flat $g" \
        "awk 'BEGIN { exit !($e < $g / 10 && $e8 < $g / 10) }'"
}

test_displacement_moves_the_silhouette() {
    # Every point 0.2 out along its normal: a sphere of radius 1.2, whose
    # disc, seen from 10 away with a 20-degree lens, has the radius
    # f tan(asin(R / 10)) pixels, f = 64 / tan(10 degrees).
    oiiotool --pattern constant:color=1 64x32 1 -d float -o one.exr
    for R in 1 1.2; do
        if [ "$R" = 1 ]; then extra=""; else extra="--displace one.exr --bump-scale 0.2"; fi
        run "$T" --solid noise --camera 0,0,10,0,0,0,20 --size 128x128 --samples 4 $extra -o d.exr
        assert_rc 0 "radius $R"
        mean=$(oiiotool d.exr --printstats 2>&1 | sed -n 's/^ *Stats Avg: *//p' | awk '{ print $4 }')
        want=$(awk -v R=$R 'BEGIN { pi = atan2(0, -1); f = 64 / (sin(pi / 18) / cos(pi / 18));
            a = atan2(R / 10, sqrt(1 - R * R / 100)); r = f * sin(a) / cos(a);
            print pi * r * r / (128 * 128) }')
        assertTrue "radius $R: coverage $mean, the disc's $want" \
            "awk 'BEGIN { e = $mean / $want - 1; exit !(e < 0.01 && e > -0.01) }'"
    done
    refused_untouched texrender "$T" --solid noise --object plane --displace one.exr -o o.exr
}

test_every_refusal_comes_before_any_file_is_read() {
    # None of these files exists: a refusal that came after reading would
    # say so and exit 1; the job's own check exits 2 first.
    for args in "--bump no1.exr --normal-map no2.exr" "--object plane --displace no1.exr" \
        "--specular-map no1.exr" "--env no1.exr --roughness 0.3 --specular-map no2.exr" \
        "--rotate 30" "--exposure 1" "--object plane --camera orthographic" \
        "--env no1.exr --size 40000x40000"; do
        # shellcheck disable=SC2086
        refused_untouched texrender "$T" no0.exr $args -o o.exr
    done
}

test_opacity_shows_what_is_behind() {
    # Opacity 1/2 everywhere on an unlit white sphere: the front half over
    # the back half inside, alpha 1/2 + 1/2 x 1/2; 0 shows the environment.
    oiiotool --pattern constant:color=0.5 16x16 1 -d float -o half.exr
    run "$T" --solid noise --opacity half.exr --object sphere --camera orthographic --size 64x64 \
        -o o.exr
    assert_rc 0 "opacity 1/2"
    assertEquals "alpha at the centre" "0.750000" "$(pixel o.exr 32 32 | awk '{ print $4 }')"
    oiiotool --pattern constant:color=0 16x16 1 -d float -o clear.exr
    detailed_latlong env.exr
    for o in teapot sphere; do
        run "$T" --opacity clear.exr --object $o --camera 0,0,4,0,0,0,35 --env env.exr --ks 0.5 \
            --size 64x64 -o "clear-$o.exr"
        assert_rc 0 "clear $o"
    done
    idiff -q -fail 1e-6 clear-teapot.exr clear-sphere.exr >/dev/null 2>&1
    assertTrue "a clear teapot and a clear sphere are the same background" $?
    oiiotool clear-teapot.exr --printstats 2>&1 | grep -q 'Stats Max: [0-9.]* [0-9.]* [0-9.]* 1.000000'
    assertTrue "the background is there" $?
}

test_band_limited_solid_texture_beats_point_sampling_on_a_receding_plane() {
    # The reference: 8 x 8 samples a pixel. One sample band-limited by the
    # pixel's size against one sample of every octave.
    args="--object plane --solid turbulence --solid-scale 16 --size 160x120"
    run "$T" $args --samples 8 -o ref.exr
    assert_rc 0 "reference"
    run "$T" $args -o limited.exr
    run "$T" $args --no-solid-antialias -o aliased.exr
    a=$(rms limited.exr ref.exr)
    b=$(rms aliased.exr ref.exr)
    # (Measured 0.0178 against 0.160: 35.0 dB against 15.9 dB.)
    assertTrue "band-limited RMS $a at least 10 dB below point-sampled $b" \
        "awk 'BEGIN { exit !($a < 0.316 * $b) }'"
}

test_filters_on_a_sphere_rank_against_exact() {
    oiiotool --pattern checker:width=4:height=4:color1=0,0,0:color2=1,1,1 512x256 3 -d float -o c.exr
    psnr() {
        "$T" c.exr --object sphere --uv-scale 2 --size 96x96 --filter "$1" --stats -o o.exr 2>&1 \
            | sed -n 's/.* vs exact: RMSE .*, PSNR \(.*\) dB/\1/p'
    }
    # (EWA's Gaussian is not the exact filter's box: on this sphere it
    # measures within 0.5 dB of trilinear, either side.)
    p_point=$(psnr point)
    p_bil=$(psnr bilinear)
    p_mip=$(psnr mip-nearest)
    p_tri=$(psnr trilinear)
    p_ewa=$(psnr ewa)
    assertTrue "PSNR point $p_point < bilinear $p_bil < mip-nearest $p_mip < trilinear $p_tri" \
        "awk 'BEGIN { exit !($p_point < $p_bil && $p_bil < $p_mip && $p_mip < $p_tri) }'"
    assertTrue "PSNR ewa $p_ewa above mip-nearest $p_mip" "awk 'BEGIN { exit !($p_mip < $p_ewa) }'"
    run "$T" c.exr --size 64x64 --compare sheet.exr -o o.exr
    assert_rc 0 "compare"
    assertTrue "the sheet is result | reference | heat ($(iinfo sheet.exr))" \
        "iinfo sheet.exr | grep -q '192 x *64'"
}

test_same_bytes_for_any_thread_count() {
    detailed_latlong env.exr
    oiiotool --pattern checker:width=8:height=8:color1=0.2,0.1,0.05:color2=0.9,0.8,0.7 64x64 3 -d float -o c.exr
    oiiotool --pattern noise:type=uniform:min=0:max=1:seed=5 64x64 1 -d float -o h.exr
    # Software records the output name: each written under one name in turn.
    for n in 1 2 3; do
        run "$T" c.exr --object torus --bump h.exr --env env.exr --kd 0.6 --ks 0.4 \
            --samples 2 --size 48x48 --threads $n -o x.exr
        assert_rc 0 "threads $n"
        mv x.exr "t$n.exr"
        run "$T" --object cube --solid marble --light 1,2,3 --ks 0.3 --size 48x48 --threads $n \
            -o x.exr
        assert_rc 0 "marble, threads $n"
        mv x.exr "m$n.exr"
    done
    assertTrue "torus: threads 1 and 2" "cmp -s t1.exr t2.exr"
    assertTrue "torus: threads 1 and 3" "cmp -s t1.exr t3.exr"
    assertTrue "marble: threads 1 and 3" "cmp -s m1.exr m3.exr"
}

test_refusals_are_clean() {
    oiiotool --pattern constant:color=0.5,0.5,0.5 8x8 3 -d float -o k.exr
    refused_untouched texrender "$T" k.exr --object dodecahedron -o o.exr
    refused_untouched texrender "$T" k.exr --bump k.exr --normal-map k.exr -o o.exr
    refused_untouched texrender "$T" k.exr --diffuse-map k.exr -o o.exr
    refused_untouched texrender "$T" k.exr --rotate 90 -o o.exr
    refused_untouched texrender "$T" k.exr --solid plaid -o o.exr
    refused_untouched texrender "$T" k.exr --size 60000x60000 -o o.exr
    refused_untouched texrender "$T" k.exr --light 0,0,0 -o o.exr
    refused_untouched texrender "$T" -o o.exr
    refused_untouched texrender "$T" k.exr --albedo k.exr -o o.exr
    snapshot
    run "$T" k.exr --env missing.exr -o o.exr
    assert_clean_failure 1 texrender
    assert_stderr_contains "texrender: missing.exr: "
    run "$T" k.exr --bump missing.exr -o o.exr
    assert_clean_failure 1 texrender
    assert_stderr_contains "texrender: missing.exr: "
}

# An --exposure that takes the environment past the largest float is
# refused naming the file and the figures (it rendered 492 NaN pixels); an
# environment at the end of a float's range renders finite.
test_exposure_past_the_float_range_is_refused_and_huge_lights_stay_finite() {
    oiiotool --pattern constant:color=1e30,1e30,1e30 64x32 3 -d float -o e30.exr
    make_color_exr c.exr 32 32
    snapshot
    run "$T" c.exr --env e30.exr --exposure 64 --size 32x32 -o out.exr
    assert_clean_failure 1 texrender
    assert_stderr_contains "texrender: e30.exr: --exposure 64 scales its largest texel, 1e+30, to 1.84467e+49"
    make_huge_exr huge.exr 64 32
    for opts in "--ks 0.5" "--ks 0.5 --kd 0.5" "--filter exact"; do
        # shellcheck disable=SC2086
        run "$T" c.exr --env huge.exr $opts --size 32x32 -o out.exr
        assert_rc 0 "$opts"
        assertEquals "$opts: NaN/Inf values" 0 "$(nonfinite_count out.exr)"
    done
}

run_shunit2
