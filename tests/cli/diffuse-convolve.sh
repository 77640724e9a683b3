#!/bin/sh
# diffuse-convolve: the white furnace for both methods, units, an analytic
# map, the SH coefficient file out and back in, cube outputs, pipes,
# refusals, and OpenEXR's brute-force blur as a peer.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/diffuse-convolve"

# The Node checks (three.js, Babylon.js, ktx-parse, gltf-validator) need
# tests/node's packages: say what to run rather than fail on empty output.
oneTimeSetUp() {
    for p in three @babylonjs/core ktx-parse gltf-validator; do
        [ -d "$TEXKIT_SOURCE/tests/node/node_modules/$p" ] || {
            echo "tests/node has no $p: run scripts/install-deps.sh (npm ci in tests/node)" >&2
            exit 1
        }
    done
}

# avg FILE ROW: the mean of one row's first channel.
row_mean() {
    oiiotool "$1" --ch 0 --crop "$(iinfo "$1" | sed -n 's/.*: *\([0-9]*\) x.*/\1/p')x1+0+$2" \
        --printstats | sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p'
}
near() {  # A B TOL
    awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t) }'
}
# largest_difference A B: of two files of nine "(r, g, b); // ..." lines.
largest_difference() {
    paste -d' ' "$1" "$2" | tr -d '(),;' | awk '{ for (c = 1; c <= 3; c++) { d = $c - $(c + 8)
        if (d < 0) d = -d; if (d > m) m = d } } END { print m + 0 }'
}
# rgbd_texels PNG: "x y r g b" of an RGBD PNG decoded (rgb^2.2 / D, the
# bytes as OpenImageIO reads them, alpha unassociated), y turned back top to
# bottom (EXT_lights_image_based's flip); rows in order.
rgbd_texels() {
    oiiotool --iconfig oiio:UnassociatedAlpha 1 --dumpdata "$1" |
        sed -n 's/^ *Pixel (\([0-9]*\), \([0-9]*\)): \([0-9]*\) \([0-9]*\) \([0-9]*\) \([0-9]*\) .*/\1 \2 \3 \4 \5 \6/p' |
        awk '{ if ($2 + 1 > h) h = $2 + 1; l[NR] = $0 } END { for (i = 1; i <= NR; i++) {
            split(l[i], f, " "); d = f[6] / 255
            printf "%d %d %.9g %.9g %.9g\n", f[1], h - 1 - f[2], (f[3] / 255) ^ 2.2 / d,
                (f[4] / 255) ^ 2.2 / d, (f[5] / 255) ^ 2.2 / d } }' | sort -k2,2n -k1,1n
}
# exr_texels EXR: "x y r g b" of its first three channels, rows in order.
exr_texels() {
    oiiotool --dumpdata "$1" | sed -n 's/^ *Pixel (\([0-9]*\), \([0-9]*\)): \([^ ]*\) \([^ ]*\) \([^ ]*\).*/\1 \2 \3 \4 \5/p'
}
# worst_per_channel A B: the largest |a - b| / b, channel by channel, over
# the texels of two "x y r g b" files, and how many texels.
worst_per_channel() {
    paste "$1" "$2" | awk '{ for (c = 3; c <= 5; c++) { d = $c - $(c + 5); if (d < 0) d = -d
        r = d / $(c + 5); if (r > m) m = r } } END { print m + 0, NR }'
}
# worst_relative A B: the largest |a - b| / max(b's r, g, b) over the
# texels of two "x y r g b" files, and how many texels.
worst_relative() {
    paste "$1" "$2" | awk '{ m = $8; if ($9 > m) m = $9; if ($10 > m) m = $10
        for (c = 3; c <= 5; c++) { d = $c - $(c + 5); if (d < 0) d = -d; if (d / m > w) w = d / m } }
        END { print w + 0, NR }'
}

test_white_furnace_for_both_methods() {
    oiiotool --pattern constant:color=0.7,0.7,0.7 256x128 3 -d float -o white.exr
    for m in sh exact; do
        run "$T" --method $m white.exr -o out.exr --width 32
        assert_rc 0 "$m"
        lo=$(oiiotool out.exr --printstats | sed -n 's/^ *Stats Min: *\([^ ]*\).*/\1/p')
        hi=$(oiiotool out.exr --printstats | sed -n 's/^ *Stats Max: *\([^ ]*\).*/\1/p')
        assertTrue "$m: 0.7 everywhere ($lo..$hi)" "near $lo 0.7 7e-5 && near $hi 0.7 7e-5"
    done
    run "$T" --irradiance white.exr -o e.exr --width 32
    hi=$(oiiotool e.exr --printstats | sed -n 's/^ *Stats Max: *\([^ ]*\).*/\1/p')
    assertTrue "--irradiance is pi times: $hi" "near $hi 2.19911 3e-4"
}

test_phong_keeps_a_constant_and_exponent_one_is_diffuse() {
    oiiotool --pattern constant:color=0.7,0.7,0.7 256x128 3 -d float -o white.exr
    run "$T" --method exact --phong 20 white.exr -o p.exr --width 32
    assert_rc 0 "--phong 20"
    hi=$(oiiotool p.exr --printstats | sed -n 's/^ *Stats Max: *\([^ ]*\).*/\1/p')
    assertTrue "white stays white under the lobe: $hi" "near $hi 0.7 1e-3"
    make_color_exr env.exr 64 32
    for m in sh exact; do
        "$T" --method $m env.exr -o d.exr --width 32
        "$T" --method $m --phong 1 env.exr -o p1.exr --width 32
        assertTrue "$m: --phong 1 is the diffuse map" "idiff -fail 1e-6 d.exr p1.exr >/dev/null"
    done
    run "$T" --phong 10 --irradiance env.exr -o x.exr
    assert_rc 2 "--phong with --irradiance"
}

test_ggx_mips_and_shading() {
    oiiotool --pattern constant:color=0.5,0.25,0.125 128x64 3 -d float -o c.exr
    run "$T" --mips c.exr -o m.exr --width 64
    assert_rc 0 "--mips"
    assertTrue "7 levels: $(iinfo -v m.exr | grep MIP)" \
        "iinfo -v m.exr | grep -q 'MIP-map levels: 64x32 32x16 16x8 8x4 4x2 2x1 1x1'"
    v=$(oiiotool m.exr --printstats | sed -n 's/^ *Stats Max: *//p')
    assertEquals "constant stays constant" "0.500000 0.250000 0.125000 (float)" "$v"
    assertTrue "lat-long tagged" "exrheader m.exr | grep -q 'envmap.*latitude'"
    run "$T" --mips --layout vstrip --size 16 c.exr -o mc.exr
    assertTrue "cube chain: $(iinfo -v mc.exr | grep MIP)" \
        "iinfo -v mc.exr | grep -q 'MIP-map levels: 16x96 8x48 4x24 2x12 1x6 1x3 1x1'"
    # A sphere in a constant world: diffuse and specular both give the
    # constant back, so the disc holds (kd + ks) L and the corners 0.
    run "$T" --shade sphere --shade-size 32 --ggx 0.4 --kd 0.5 --ks 0.25 c.exr -o s.exr
    assert_rc 0 "--shade sphere"
    centre=$(oiiotool s.exr --crop 1x1+16+16 --printstats | sed -n 's/^ *Stats Max: *\([^ ]*\).*/\1/p')
    corner=$(oiiotool s.exr --crop 1x1+0+0 --printstats | sed -n 's/^ *Stats Max: *\([^ ]*\).*/\1/p')
    assertTrue "centre 0.375: $centre" "near $centre 0.375 1e-4"
    assertEquals "corner" "0.000000" "$corner"
    # Per-pixel view vectors equal to the constant give the same picture.
    "$T" --shade sphere --shade-size 32 --ggx 0.4 --view 0.2,0.3,1 c.exr -o v1.exr
    oiiotool --pattern constant:color=0.2,0.3,1 32x32 3 -d float -o view.exr
    "$T" --shade sphere --shade-size 32 --ggx 0.4 --view view.exr c.exr -o v2.exr
    assertTrue "view image == constant view" "idiff -fail 0 -warn 0 v1.exr v2.exr >/dev/null"
    oiiotool --pattern constant:color=0,0,1 8x8 3 -d float -o small.exr
    snapshot
    run "$T" --shade sphere --shade-size 32 --view small.exr c.exr -o v3.exr
    assert_clean_failure 1 diffuse-convolve
    assert_stderr_contains "small.exr: a view image must be 32x32"
    run "$T" --ggx 0.3 --phong 10 c.exr -o x.exr
    assert_clean_failure 2 diffuse-convolve
    run "$T" --ggx 5 c.exr -o x.exr
    assert_clean_failure 2 diffuse-convolve
}

test_light_from_above_matches_the_closed_form() {
    # L = 1 - v (1 at the zenith, 0 at the nadir): E/pi is 3/4 facing up and
    # 1/4 facing down; OpenEXR's texel centres put rows 0 and 31 on the poles.
    oiiotool --pattern fill:top=1,1,1:bottom=0,0,0 256x128 3 -d float -o grad.exr
    for m in sh exact; do
        "$T" --method $m grad.exr -o g.exr --width 64
        up=$(row_mean g.exr 0) down=$(row_mean g.exr 31)
        assertTrue "$m up $up" "near $up 0.75 2e-4"
        assertTrue "$m down $down" "near $down 0.25 2e-4"
    done
}

test_sh_coefficients_out_and_back_in() {
    make_color_exr env.exr 64 32
    run "$T" env.exr -o a.exr --sh-out sh.txt --width 32
    assert_rc 0 "--sh-out"
    assertEquals "nine lines" 9 "$(wc -l <sh.txt)"
    assertEquals "l m order" "0 0;1 -1;1 0;1 1;2 -2;2 -1;2 0;2 1;2 2" \
        "$(cut -d' ' -f1,2 sh.txt | tr '\n' ';' | sed 's/;$//')"
    assertEquals "five fields" 5 "$(awk '{ print NF }' sh.txt | sort -u)"
    run "$T" --sh-in sh.txt -o b.exr --width 32
    assert_rc 0 "--sh-in"
    assertTrue "same map from the file" "idiff -fail 1e-6 a.exr b.exr >/dev/null"
    run "$T" env.exr -o c.exr --sh-out - --width 32
    assertTrue "--sh-out - prints them" "cmp -s sh.txt '$CAP/out'"
    snapshot
    run "$T" env.exr -o - --sh-out -
    assert_clean_failure 2 diffuse-convolve
    printf '0 0 1 2 3\n1 1 4 5 6\n' >bad.txt
    snapshot
    run "$T" --sh-in bad.txt -o x.exr
    assert_clean_failure 1 diffuse-convolve
    assert_stderr_contains "diffuse-convolve: bad.txt: line 2"
}

test_cube_outputs_and_inputs() {
    make_color_exr env.exr 128 64
    run "$T" --method exact env.exr -o c.exr --layout vstrip --size 16
    assert_rc 0 "vstrip"
    assertTrue "16x96: $(iinfo c.exr)" "iinfo c.exr | grep -q '16 x   96'"
    assertTrue "OpenEXR cube" "exrheader c.exr | grep -q 'envmap.*cube'"
    "$TEXKIT_BIN/latlong2cube" env.exr -o cube.exr --size 32
    "$T" --method exact env.exr -o from_ll.exr --width 32
    "$T" --method exact cube.exr -o from_cube.exr --width 32
    assertTrue "the same irradiance from either layout" \
        "idiff -fail 0.01 -failrelative 0.02 from_ll.exr from_cube.exr >/dev/null"
}

test_pipes_and_bad_input() {
    make_color_exr env.exr 64 32
    "$T" env.exr -o file.exr --width 16
    "$T" - -o - --width 16 <env.exr >pipe.exr
    assertTrue "pipe == file" "idiff -fail 0 -warn 0 file.exr pipe.exr >/dev/null"
    make_color_exr odd.exr 50 30
    snapshot
    run "$T" odd.exr -o out.exr
    assert_clean_failure 1 diffuse-convolve
    assert_stderr_contains "diffuse-convolve: odd.exr: image is 50x30"
    run "$T" --method fast odd.exr -o out.exr
    assert_clean_failure 2 diffuse-convolve
}

test_close_to_exrenvmap_blur() {
    have exrenvmap || startSkipping
    oiiotool --pattern fill:top=1,1,1:bottom=0,0,0 256x128 3 -d float -o grad.exr
    exrenvmap -b -l -w 64 grad.exr e.exr >/dev/null 2>&1
    "$T" --method exact grad.exr -o t.exr --width 64
    # exrenvmap weights its cube texels by sqrt(1 + a^2 + b^2) where the
    # solid angle is (1 + a^2 + b^2)^(-3/2); on this smooth map that still
    # keeps it within 4% of the true convolution.
    rel=$(oiiotool t.exr e.exr --ch R,G,B --absdiff e.exr --ch R,G,B --div --printstats |
          sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p')
    assertTrue "mean relative difference $rel" "near $rel 0 0.04"
}

# No output may name an input or another output: exit 2, nothing touched.
test_outputs_naming_inputs_or_each_other_are_refused() {
    make_latlong ll.exr 64
    oiiotool --pattern constant:color=0.5,0.5,1 16x16 3 -d float -o n.exr
    refused_untouched diffuse-convolve "$T" ll.exr --sh-out ll.exr -o d.exr
    refused_untouched diffuse-convolve "$T" ll.exr --sh-out d.exr -o d.exr
    refused_untouched diffuse-convolve "$T" --shade n.exr ll.exr -o n.exr
    "$T" ll.exr --sh-out ll.sh -o d.exr 2>/dev/null
    refused_untouched diffuse-convolve "$T" --sh-in ll.sh -o ll.sh
}

# Two outputs, both or neither: a --sh-out that cannot be written leaves
# no -o file either.
test_sh_out_and_output_are_all_or_nothing() {
    make_latlong ll.exr 64
    snapshot
    run "$T" ll.exr --sh-out no/such/folder/l.sh -o d.exr
    assert_clean_failure 1 diffuse-convolve
}

test_mips_into_a_format_without_levels_is_a_usage_error() {
    make_latlong ll.exr 64
    snapshot
    run "$T" --mips ll.exr -o x.png
    assert_clean_failure 2 diffuse-convolve
}

test_numbers_out_of_range_are_usage_errors() {
    make_latlong ll.exr 64
    snapshot
    for opt in "--ggx -1" "--ggx nan" "--ggx 2" "--phong nan" "--kd nan" "--ks inf" \
        "--view nan,0,1" "--view 0,0,1," "--order 1.5"; do
        # shellcheck disable=SC2086
        run "$T" ll.exr -o d.exr $opt
        assert_clean_failure 2 diffuse-convolve
    done
}

test_mips_tiff_to_a_pipe_has_every_level() {
    make_latlong ll.exr 64
    "$T" --mips ll.exr --format tx -o - 2>"$CAP/err" | cat >pipe.tx
    "$T" --mips ll.exr -o file.tx 2>/dev/null
    assertEquals "levels through a pipe" "$(iinfo -v file.tx | grep -E 'MIP-map levels|subimages')" \
        "$(iinfo -v pipe.tx | grep -E 'MIP-map levels|subimages')"
    assertTrue "every level down to 1x1" "iinfo -v pipe.tx | grep -E 'MIP-map levels|subimages' | grep -q ' 1x1'"
}

# --mips files are MIP-mapped textures (OIIO sees levels, not subimages)
# that record every level's roughness k/(levels-1).
test_mips_files_are_textures_with_every_levels_roughness() {
    make_latlong ll.exr 64
    run "$T" --mips --width 32 ll.exr -o g.exr
    assert_rc 0 "--mips to EXR"
    run "$T" --mips --width 32 ll.exr -o g.tif
    assert_rc 0 "--mips to TIFF"
    for f in g.exr g.tif; do
        assertTrue "$f: MIP levels" "iinfo -v $f | grep -q 'MIP-map levels: 32x16 16x8 8x4 4x2 2x1 1x1'"
        assertTrue "$f: an environment texture" "iinfo -v $f | grep -q 'textureformat: \"LatLong Environment\"'"
    done
    assertEquals "EXR: the roughness of each of the 6 levels" \
        "texkit:roughness: 0, 0.2, 0.4, 0.6, 0.8, 1" \
        "$(iinfo -v g.exr | sed -n 's/^ *\(texkit:roughness: .*\)/\1/p')"
    # One description per TIFF directory, level 0 first (read as bytes:
    # OIIO shows level 0's description for every level).
    assertEquals "TIFF: each level's roughness, in level order" "0 0.2 0.4 0.6 0.8 1" \
        "$(grep -a -o 'texkit:roughness=[0-9.]*' g.tif | sed 's/.*=//' | tr '\n' ' ' | sed 's/ $//')"
}

test_min_size_stops_the_roughness_levels() {
    # cmgen's chain stops at 16^2: --min-size 4 on 16^2 faces gives three
    # prefiltered levels (roughness 0, 0.5, 1); an EXR's chain goes on with
    # area averages that keep the last roughness; a KTX2 stops there.
    make_latlong ll.exr 64
    run "$T" --mips --layout vstrip --size 16 --min-size 4 ll.exr -o m.exr
    assert_rc 0 "--min-size"
    assertTrue "every level" "iinfo -v m.exr | grep -q 'MIP-map levels: 16x96 8x48 4x24 2x12 1x6 1x3 1x1'"
    assertEquals "texkit:roughness: 0, 0.5, 1, 1, 1, 1, 1" \
        "$(iinfo -v m.exr | sed -n 's/^ *\(texkit:roughness: .*\)/\1/p')"
    run "$T" --mips --layout vstrip --size 16 --min-size 4 ll.exr -o m.ktx2
    assert_rc 0 "--min-size to KTX2"
    node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" m.ktx2 >info 2>&1
    assertEquals "three levels" "levels 3" "$(grep '^levels ' info)"
    refused_untouched diffuse-convolve "$T" --min-size 4 ll.exr -o x.exr
}

test_roughness_mappings_are_the_consumers() {
    # Values from each consumer's formula (the unit tests check them
    # against its shader's inverse); recorded in the file, every level.
    make_latlong ll.exr 64
    run "$T" --mips --layout vstrip --size 16 --roughness-mapping filament ll.exr -o f.exr
    assert_rc 0 "filament"
    assertEquals "texkit:roughness: 0, 0.133975, 0.292893, 0.5, 1, 1, 1" \
        "$(iinfo -v f.exr | sed -n 's/^ *\(texkit:roughness: .*\)/\1/p')"
    run "$T" --mips --layout vstrip --size 32 --min-size 4 --roughness-mapping unreal ll.exr -o u.ktx2
    assert_rc 0 "unreal to KTX2"
    node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" u.ktx2 >info 2>&1
    assertEquals "2^((1 - log2 face) / 1.2)" "texkit:roughness 0 0.176777 0.31498 0.561231" \
        "$(grep '^texkit:roughness ' info)"
    run "$T" --mips --layout vstrip --size 32 --roughness-mapping threejs ll.exr -o t.exr
    assert_rc 0 "threejs"
    assertEquals "roughnessToMip's knots" \
        "texkit:roughness: 0, 0.21, 0.305, 0.4, 0.533333, 0.666667, 0.666667, 0.666667" \
        "$(iinfo -v t.exr | sed -n 's/^ *\(texkit:roughness: .*\)/\1/p')"
    # Set by face sizes: not for a lat-long; and only with --mips.
    refused_untouched diffuse-convolve "$T" --mips --roughness-mapping unreal ll.exr -o x.exr
    refused_untouched diffuse-convolve "$T" --ggx 0.5 --roughness-mapping filament ll.exr -o x.exr
    refused_untouched diffuse-convolve "$T" --mips --roughness-mapping ue4 ll.exr -o x.exr
}

test_filament_mapping_is_what_cmgen_prints() {
    command -v cmgen >/dev/null || startSkipping
    # cmgen --ibl-ld prints each level's perceptual roughness; its chain of
    # 64^2 faces stops at 16^2, as --min-size 16 does.
    oiiotool --pattern constant:color=1,1,1 64x32 3 -d float --compression none -o w.exr
    mkdir cm
    cm=$(cmgen --size=64 --ibl-ld=cm w.exr 2>&1 | sed -n 's/.*roughness (perceptual) = \([0-9.]*\).*/\1/p' | tr '\n' ' ')
    run "$T" --mips --layout vstrip --size 64 --min-size 16 --roughness-mapping filament w.exr -o f.exr
    assert_rc 0 "filament"
    tk=$(iinfo -v f.exr | sed -n 's/^ *texkit:roughness: *//p' | tr -d ',' | cut -d' ' -f1-3)
    assertEquals "three levels" "3" "$(echo "$cm" | wc -w)"
    i=1
    for r in $cm; do
        assertTrue "level $i: cmgen $r, texkit $(echo "$tk" | cut -d' ' -f$i)" \
            "near $r $(echo "$tk" | cut -d' ' -f$i) 5e-4"
        i=$((i + 1))
    done
}

test_rotate_and_exposure_act_on_the_input() {
    # The exact irradiance of a turned map is the turned irradiance; +1 EV
    # doubles it.
    oiiotool --pattern checker:width=8:height=8:color1=1,0.2,0.1:color2=0.1,0.5,1 64x32 3 \
        --pattern fill:top=2,1,0:bottom=0,1,2 64x32 3 --add -d float -o in.exr
    "$T" --method exact --size 8 in.exr -o 'a_%.exr'
    run "$T" --method exact --size 8 --rotate 90 --exposure 1 in.exr -o 'r_%.exr'
    assert_rc 0 "--rotate 90 --exposure 1"
    oiiotool a_+Z.exr --mulc 2 -o want.exr
    assertTrue "+X <- 2 x +Z" "oiiotool r_+X.exr want.exr --fail 1e-5 --diff >/dev/null"
    refused_untouched diffuse-convolve "$T" --sh-in in.exr --rotate 90 -o x.exr
}

test_sh_in_threejs_form_is_what_threejs_evaluates() {
    # A dim sky with a bright patch off the centre: three.js's own
    # SphericalHarmonics3.getIrradianceAt on the LightProbe JSON, in the
    # direction three.js shows each texel at, against texkit's SH map.
    oiiotool --pattern constant:color=5,3,1 4x4 3 --pattern constant:color=0.1,0.2,0.3 64x32 3 \
        --paste +10+9 -d float -o sky.exr
    run "$T" sky.exr --irradiance --width 16 -o e.exr --sh-out p.json --sh-format threejs
    assert_rc 0 "--sh-format threejs"
    assertTrue "a LightProbe" "grep -q '\"type\": \"LightProbe\"' p.json"
    node "$TEXKIT_SOURCE/tests/node/threejs-irradiance.mjs" p.json 16 8 >js.txt
    exr_texels e.exr >tk.txt
    worst=$(worst_per_channel js.txt tk.txt)
    assertEquals "every texel" "128" "$(echo "$worst" | cut -d' ' -f2)"
    assertTrue "three.js agrees to 1e-5: $worst" "near $(echo "$worst" | cut -d' ' -f1) 0 1e-5"
    refused_untouched diffuse-convolve "$T" sky.exr --order 3 --sh-out q.json --sh-format threejs -o x.exr
    refused_untouched diffuse-convolve "$T" sky.exr --sh-format filament -o x.exr
}

test_sh_in_gltf_form_is_what_babylon_evaluates() {
    # The same sky through Babylon.js's glTF loader and its shader's SH sum
    # (EXT_lights_image_based irradianceCoefficients, on the gl cube's
    # axes), against texkit's E/pi map. The patch is off the centre, so a
    # sign or an axis wrong shows.
    oiiotool --pattern constant:color=5,3,1 4x4 3 --pattern constant:color=0.1,0.2,0.3 64x32 3 \
        --paste +10+9 -d float -o sky.exr
    run "$T" sky.exr --width 16 -o e.exr --sh-out g.json --sh-format gltf
    assert_rc 0 "--sh-format gltf"
    node "$TEXKIT_SOURCE/tests/node/babylon-irradiance.mjs" g.json 16 8 >js.txt
    exr_texels e.exr >tk.txt
    worst=$(worst_per_channel js.txt tk.txt)
    assertEquals "every texel" "128" "$(echo "$worst" | cut -d' ' -f2)"
    assertTrue "Babylon.js agrees to 1e-5: $worst" "near $(echo "$worst" | cut -d' ' -f1) 0 1e-5"
}

test_sh_in_filament_form_is_cmgens() {
    # White furnace: E/pi = 0.7, so c0 = 0.7 and the rest 0, as Filament's
    # shader sums them.
    oiiotool --pattern constant:color=0.7,0.7,0.7 64x32 3 -d float --compression none -o w.exr
    run "$T" w.exr --sh-out f.txt --sh-format filament -o e.exr
    assert_rc 0 "--sh-format filament"
    assertEquals "nine lines" "9" "$(grep -c 'irradiance, pre-scaled base' f.txt)"
    c0=$(sed -n '1s/^( *\([-0-9.]*\),.*/\1/p' f.txt)
    assertTrue "c0 = 0.7: $c0" "near $c0 0.7 1e-6"
    # An HDRI with alpha: the forms take R, G and B.
    oiiotool --pattern constant:color=0.7,0.7,0.7,1 64x32 4 -d float -o w4.exr
    run "$T" w4.exr --sh-out f4.txt --sh-format filament -o e4.exr
    assert_rc 0 "--sh-format filament of RGBA"
    assertTrue "the same nine as RGB" "cmp -s f.txt f4.txt"
    # cmgen's window at cutoff 4 scales band 1 by (sin(pi/4) / (pi/4))^4
    # = 0.65704 and band 2 by (sin(pi/2) / (pi/2))^4 = 0.16423.
    oiiotool --pattern constant:color=5,3,1 8x8 3 --pattern constant:color=0.1,0.2,0.3 64x32 3 \
        --paste +20+9 -d float -o patch.exr
    "$T" patch.exr --sh-out raw.txt -o e.exr
    "$T" patch.exr --sh-out win.txt --sh-window 4 -o e.exr
    r1=$(paste -d' ' raw.txt win.txt | awk '$1 == 1 && $2 == -1 { print $8 / $3 }')
    r2=$(paste -d' ' raw.txt win.txt | awk '$1 == 2 && $2 == 0 { print $8 / $3 }')
    assertTrue "band 1 x 0.65704: $r1" "near $r1 0.65704 1e-4"
    assertTrue "band 2 x 0.16423: $r2" "near $r2 0.16423 1e-4"
    refused_untouched diffuse-convolve "$T" --sh-in raw.txt --sh-window 4 -o x.exr
    refused_untouched diffuse-convolve "$T" patch.exr --sh-out x.txt --sh-window bogus -o x.exr
    assert_stderr_contains "no, auto or a cutoff"
    # A command-line problem: exit 2 before the input is read.
    for order in 0 3 16; do
        refused_untouched diffuse-convolve "$T" patch.exr --order $order --sh-out x.txt \
            --sh-window auto -o x.exr
        assert_stderr_contains "needs --order 2"
    done
    command -v cmgen >/dev/null || startSkipping
    # The same numbers as cmgen --sh-shader (without its ringing window),
    # to cmgen's own resampling error, on the sky with a patch.
    oiiotool --pattern constant:color=5,3,1 16x16 3 --pattern constant:color=0.1,0.2,0.3 256x128 3 \
        --paste +40+36 -d float --compression none -o sky.exr
    "$T" sky.exr --sh-out tk.txt --sh-format filament -o e.exr
    cmgen --sh=3 --sh-shader --sh-window=no sky.exr 2>&1 | tr '\r' '\n' | grep 'pre-scaled base' >cm.txt
    assertEquals "cmgen printed nine" "9" "$(wc -l <cm.txt)"
    worst=$(largest_difference tk.txt cm.txt)
    assertTrue "within 0.01 of cmgen: $worst" "near $worst 0 0.01"
    "$T" sky.exr --sh-out tk.txt --sh-format filament --sh-window 4 -o e.exr
    cmgen --sh=3 --sh-shader --sh-window=4 sky.exr 2>&1 | tr '\r' '\n' | grep 'pre-scaled base' >cm.txt
    worst=$(largest_difference tk.txt cm.txt)
    assertTrue "windowed at 4, within 0.01 of cmgen's: $worst" "near $worst 0 0.01"
    # cmgen's default window, its own choice of cutoff: a sun on black as a
    # cross both read texel for texel (no resampling: unwindowed, the nine
    # agree to 1e-4), where the search picks about 3.3 bands. cmgen takes
    # a cross's faces as seen from inside (it mirrors only what it writes):
    # texkit's threejs frame; read as gl, L11 changes sign.
    oiiotool --pattern constant:color=1000,1000,1000 2x2 3 --pattern constant:color=0,0,0 256x128 3 \
        --paste +100+30 -d float -o sun.exr
    "$TEXKIT_BIN/latlong2cube" sun.exr --layout hcross --convention threejs --size 64 -o sunx.exr
    oiiotool sunx.exr --ch R,G,B -d float --compression none -o sunx_raw.exr
    run "$T" sunx_raw.exr --convention threejs --sh-out tk.txt --sh-format filament \
        --sh-window auto \
        -o e.exr -v
    assert_rc 0 "--sh-window auto"
    assertContains "says its cutoff" "$(stderr_text)" "cutoff 3."
    cmgen --sh=3 --sh-shader sunx_raw.exr 2>&1 | tr '\r' '\n' | grep 'pre-scaled base' >cm.txt
    worst=$(largest_difference tk.txt cm.txt)
    assertTrue "auto: within 1e-4 of cmgen's default: $worst" "near $worst 0 1e-4"
    "$T" sunx_raw.exr --convention threejs --sh-out tk4.txt --sh-format filament --sh-window 4 \
        -o e.exr
    worst=$(largest_difference tk4.txt cm.txt)
    assertFalse "and a cutoff of 4 is not it: $worst" "near $worst 0 1e-3"
}

test_bundle_is_the_whole_set_and_a_white_furnace() {
    oiiotool --pattern constant:color=0.5,0.5,0.5 64x32 3 -d float -o white.exr
    run "$T" --bundle b --size 16 --min-size 4 --roughness-mapping filament \
        --gpu-format rgba32f white.exr
    assert_rc 0 "--bundle"
    assertEquals "the set" "dfg.ktx2 ibl.gltf irradiance.ktx2 sh.txt sh_filament.txt sh_threejs.json skybox.ktx2 specular.ktx2" \
        "$(ls b | grep -v '^specular_[0-2]_[pn][xyz].png$' | tr '\n' ' ' | sed 's/ $//')"
    assertEquals "the glTF light's images: 3 levels x 6 faces" "18" "$(ls b/specular_*.png | wc -l)"
    # Its RGBD images too: 0.5 everywhere, to the encoding's step (1e-3).
    for png in b/specular_*.png; do
        bad=$(rgbd_texels "$png" | awk '$3 < 0.499 || $3 > 0.501 || $5 < 0.499 || $5 > 0.501 { n++ } END { print n + 0 }')
        assertEquals "$png: texels off 0.5" "0" "$bad"
    done
    # Every texel of every level of every cube: 0.5 (alpha 1); the exact
    # irradiance to its quadrature of the cosine (6e-4 on a 64x32 input).
    for f in skybox irradiance specular; do
        tol=5e-5
        [ $f = irradiance ] && tol=1e-3
        node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" b/$f.ktx2 >info 2>&1
        levels=$(sed -n 's/^levels //p' info)
        assertEquals "$f: six faces" "faces 6" "$(grep '^faces ' info)"
        l=0
        while [ $l -lt "$levels" ]; do
            for face in 0 1 2 3 4 5; do
                node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" b/$f.ktx2 $l $face texels >/dev/null
                bad=$(od -An -v -f texels | tr -s ' ' '\n' | sed '/^$/d' |
                    awk -v t=$tol 'NR % 4 != 0 && ($1 < 0.5 - t || $1 > 0.5 + t) { n++ } END { print n + 0 }')
                assertEquals "$f level $l face $face: texels off 0.5" "0" "$bad"
            done
            l=$((l + 1))
        done
    done
    node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" b/specular.ktx2 >info 2>&1
    assertEquals "cmgen's roughness" "texkit:roughness 0 0.292893 1" "$(grep '^texkit:roughness ' info)"
    c0=$(sed -n '1s/^( *\([-0-9.]*\),.*/\1/p' b/sh_filament.txt)
    assertTrue "Filament's c0 = E/pi = 0.5: $c0" "near $c0 0.5 1e-5"
    node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" b/dfg.ktx2 >info 2>&1
    assertEquals "DFG rg16f" "vkFormat 83" "$(grep '^vkFormat ' info)"
    # A failed run leaves no folder it made, and no file in one it did not.
    snapshot
    run "$T" --bundle nb missing.exr
    assert_clean_failure 1 diffuse-convolve
    mkdir keep
    run "$T" --bundle keep missing.exr
    assertEquals "the folder stays, empty" "" "$(ls keep)"
    refused_untouched diffuse-convolve "$T" --bundle b2 --ggx 0.5 white.exr
    refused_untouched diffuse-convolve "$T" --bundle b2 white.exr -o x.exr
    # --format other than KTX2 is a usage error, not DDS or EXR bytes in
    # .ktx2 names (or a range_check from inside).
    for f in exr tif dds; do
        refused_untouched diffuse-convolve "$T" --bundle b2 --format $f white.exr
    done
}

# Huge finite radiance: up to 1e30 the GGX tree keeps a constant map
# constant (white-furnace); beyond, the tree's float moments would
# overflow (3e38 gave 0 everywhere): refused naming the file and the way
# out, while --method exact still gives the constant.
test_huge_radiance_through_the_ggx_tree() {
    oiiotool --pattern constant:color=1e30,1e30,1e30 64x32 3 -d float -o e30.exr
    run "$T" e30.exr --ggx 0.5 --width 16 -o g30.exr
    assert_rc 0 "1e30 through the tree"
    avg=$(oiiotool g30.exr --printstats | sed -n 's/^ *Stats Avg: \([^ ]*\) .*/\1/p')
    assertTrue "constant 1e30 stays 1e30: $avg" "near $avg 1e30 1e27"
    oiiotool --pattern constant:color=3e38,3e38,3e38 64x32 3 -d float -o e38.exr
    snapshot
    run "$T" e38.exr --ggx 0.5 --width 16 -o g38.exr
    assert_clean_failure 1 diffuse-convolve
    assert_stderr_contains "diffuse-convolve: e38.exr: holds a value of 3e+38"
    assert_stderr_contains "--method exact"
    run "$T" e38.exr --ggx 0.5 --width 16 --method exact -o g38.exr
    assert_rc 0 "--method exact"
}

# Re-running into a bundle's folder leaves this run's files only; a folder
# holding anything else is refused before any work, untouched; a run
# stopped by SIGTERM leaves no folder, hidden or not; a name that is not
# UTF-8 still gives a UTF-8 ibl.gltf.
test_bundle_for_threejs_is_the_atlas_and_the_light_probe() {
    # three.js's set: the PMREM atlas (--layout cubeuv's, byte for byte:
    # one run, the same environment read once) and the LightProbe JSON of
    # --sh-format threejs; a white environment stays white in every tile
    # (the texels between tiles are 0).
    oiiotool --pattern constant:color=5,3,1 4x4 3 --pattern constant:color=0.1,0.2,0.3 64x32 3 \
        --paste +10+9 -d float -o sky.exr
    run "$T" sky.exr --bundle b --bundle-for threejs --size 16
    assert_rc 0 "--bundle-for threejs"
    assertEquals "the set" "pmrem.ktx2 sh_threejs.json" "$(ls b | tr '\n' ' ' | sed 's/ $//')"
    run "$T" sky.exr --layout cubeuv --size 16 -o a.ktx2
    assert_rc 0 "--layout cubeuv"
    assertTrue "the atlas is --layout cubeuv's" "cmp -s a.ktx2 b/pmrem.ktx2"
    run "$T" sky.exr --irradiance --width 16 -o e.exr --sh-out p.json --sh-format threejs
    assertTrue "the LightProbe is --sh-format threejs's" "cmp -s p.json b/sh_threejs.json"
    oiiotool --pattern constant:color=0.5,0.5,0.5 64x32 3 -d float -o white.exr
    run "$T" white.exr --layout cubeuv --size 16 --gpu-format rgba32f -o w.ktx2
    assert_rc 0 "--layout cubeuv of white"
    node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" w.ktx2 0 0 w.bin >info 2>&1
    assertEquals "three.js's atlas size" "width 336 height 64" \
        "$(sed -n 's/^width //p; s/^height //p' info | sed 'N; s/\n/ height /; s/^/width /')"
    # 7 tiles (the top, 16^2, and three.js's six rougher ones) of 6 faces x
    # 16^2 texels hold 0.5, all others 0.
    counts=$(node -e "const b = require('fs').readFileSync('w.bin');
        const f = new Float32Array(b.buffer, b.byteOffset, b.length / 4); let half = 0, zero = 0;
        for (let i = 0; i < f.length; i += 4)
            Math.abs(f[i] - 0.5) < 5e-5 ? ++half : f[i] === 0 ? ++zero : 0;
        console.log(half, zero, f.length / 4)")
    assertEquals "white tiles and empty texels" "$((7 * 6 * 256)) $((336 * 64 - 7 * 6 * 256)) $((336 * 64))" "$counts"
    # The atlas is not an environment map (a 3:4 image, like a cross).
    run "$T" sky.exr --layout cubeuv --size 128 -o a.exr
    snapshot
    run "$TEXKIT_BIN/cube2latlong" a.exr -o back.exr
    assert_clean_failure 1 cube2latlong
    assert_stderr_contains "is three.js"
    refused_untouched diffuse-convolve "$T" sky.exr --bundle c --bundle-for threejs --min-size 4
    refused_untouched diffuse-convolve "$T" sky.exr --bundle c --bundle-for threejs --gpu-format bc6h
    refused_untouched diffuse-convolve "$T" sky.exr --bundle-for threejs -o x.exr
    refused_untouched diffuse-convolve "$T" sky.exr --bundle c --bundle-for unity
}

test_bundle_for_filament_is_what_cmgen_deploys() {
    # cmgen --format=ktx --deploy's set, beside cmgen's own on the
    # direction-coloured map: the same names (the folder's), the same KTX 1
    # structure as an independent reader (tests/node/ktx1-info.mjs) reads
    # it, texels within cmgen's sampling (level 0 to 0.03; the GGX level to
    # 0.08: cmgen sums 1024 samples a texel; a mirrored face is off by up to
    # 2), and the "sh" key and sh.txt within 0.01 of cmgen's (its window on
    # by default, as cmgen's).
    have cmgen || { fail "cmgen missing: run scripts/install-deps.sh"; return; }
    node "$TEXKIT_SOURCE/tests/node/cube-directions.mjs" latlong dir.pfm 256
    oiiotool dir.pfm -d float --compression none -o dir.exr
    run "$T" dir.exr --bundle dk --bundle-for filament --size 32
    assert_rc 0 "--bundle-for filament"
    cmgen --format=ktx --size=32 --deploy=dc dir.exr >/dev/null 2>&1
    assertEquals "cmgen's names" "dk_ibl.ktx dk_skybox.ktx sh.txt" "$(ls dk | tr '\n' ' ' | sed 's/ $//')"
    for f in ibl skybox; do
        node "$TEXKIT_SOURCE/tests/node/ktx1-info.mjs" dk/dk_$f.ktx >tk.txt 2>&1 \
            || { fail "dk_$f.ktx: $(cat tk.txt)"; return; }
        node "$TEXKIT_SOURCE/tests/node/ktx1-info.mjs" dc/dc_$f.ktx >cm.txt
        for k in glFormat glInternalFormat width height depth arrayElements faces levels imageSizes; do
            assertEquals "$f: $k" "$(grep "^$k " cm.txt)" "$(grep "^$k " tk.txt)"
        done
    done
    levels=$(sed -n 's/^levels //p' tk.txt)
    for f in ibl skybox; do
        l=0
        [ $f = skybox ] && levels=1
        while [ $l -lt "${levels:-0}" ]; do
            tol=0.03
            [ $l -gt 0 ] && tol=0.08
            for face in 0 1 2 3 4 5; do
                node "$TEXKIT_SOURCE/tests/node/ktx1-info.mjs" dk/dk_$f.ktx $l $face a.bin >/dev/null
                node "$TEXKIT_SOURCE/tests/node/ktx1-info.mjs" dc/dc_$f.ktx $l $face b.bin >/dev/null
                e=$(node -e "const r = (f) => { const b = require('fs').readFileSync(f);
                    return new Float32Array(b.buffer, b.byteOffset, b.length / 4); };
                    const a = r('a.bin'), b = r('b.bin'); let m = 0;
                    for (let i = 0; i < a.length; i += 4)
                        for (let k = 0; k < 3; ++k) m = Math.max(m, Math.abs(a[i + k] - b[i + k]));
                    console.log(m)")
                assertTrue "$f level $l face $face: off cmgen's by $e" "awk 'BEGIN { exit !($e < $tol) }'"
            done
            l=$((l + 1))
        done
    done
    # The SH: the key of the chain and sh.txt, against cmgen's.
    node "$TEXKIT_SOURCE/tests/node/ktx1-info.mjs" dk/dk_ibl.ktx | sed -n 's/^sh //p' >tk.sh
    node "$TEXKIT_SOURCE/tests/node/ktx1-info.mjs" dc/dc_ibl.ktx | sed -n 's/^sh //p' >cm.sh
    worst=$(node -e "const f = (p) => JSON.parse(require('fs').readFileSync(p, 'utf8'))
            .trim().split(/\s+/).map(Number);
        const a = f('tk.sh'), b = f('cm.sh');
        console.log(a.length === 27 && b.length === 27
            ? Math.max(...a.map((v, i) => Math.abs(v - b[i]))) : 'count ' + a.length)")
    assertTrue "the sh key within 0.01 of cmgen's: $worst" "awk 'BEGIN { exit !($worst < 0.01) }'"
    worst=$(paste dk/sh.txt dc/sh.txt | tr -d '(),;' | awk '{ for (i = 1; i <= 3; ++i) {
        d = $i - $(i + 8); if (d < 0) d = -d; if (d > m) m = d } } END { print m + 0 }')
    assertTrue "sh.txt within 0.01 of cmgen's: $worst" "awk 'BEGIN { exit !($worst < 0.01) }'"
    refused_untouched diffuse-convolve "$T" dir.exr --bundle dq --bundle-for filament --no-gltf
    refused_untouched diffuse-convolve "$T" dir.exr --bundle dq --bundle-for filament --gpu-format astc-6x6-hdr
}

test_bundle_folder_is_replaced_whole_or_left_alone() {
    oiiotool --pattern constant:color=1,1,1 64x32 3 -d half -o white.exr
    run "$T" --bundle b --size 16 --min-size 4 white.exr
    assert_rc 0 "--bundle with its glTF light"
    run "$T" --bundle b --size 8 --min-size 4 --no-gltf white.exr
    assert_rc 0 "--bundle again, without it"
    assertEquals "this run's files only" \
        "dfg.ktx2 irradiance.ktx2 sh.txt sh_filament.txt sh_threejs.json skybox.ktx2 specular.ktx2" \
        "$(ls b | tr '\n' ' ' | sed 's/ $//')"
    echo mine >b/notes.txt
    refused_untouched diffuse-convolve "$T" --bundle b --size 8 white.exr
    assertEquals "the folder's own file kept" "mine" "$(cat b/notes.txt)"
    "$T" --bundle killed --size 256 white.exr 2>/dev/null &
    pid=$!
    sleep 0.3
    kill -TERM $pid
    wait $pid
    assertEquals "nothing left by SIGTERM" "" "$(ls -A | grep -E '^killed$|^\.texkit-')"
    cp white.exr "$(printf 'bad\377.exr')"
    run "$T" --bundle u --size 8 --min-size 4 "$(printf 'bad\377.exr')"
    assert_rc 0 "--bundle from a name that is not UTF-8"
    assertTrue "ibl.gltf is UTF-8" "iconv -f UTF-8 -t UTF-8 u/ibl.gltf >/dev/null"
}

test_bundle_gltf_light_is_what_babylon_loads() {
    # A dim sky with a patch of 40 (past RGBD's 1 in alpha) off the centre.
    oiiotool --pattern constant:color=40,24,8 4x4 3 --pattern constant:color=0.1,0.2,0.3 64x32 3 \
        --paste +10+9 -d float -o sky.exr
    run "$T" --bundle b --size 16 --min-size 4 --roughness-mapping filament sky.exr
    assert_rc 0 "--bundle"
    # Khronos's validator: a valid glTF whose images are valid PNGs.
    node "$TEXKIT_SOURCE/tests/node/gltf-validate.mjs" b/ibl.gltf >report
    assertEquals "validator: $(cat report)" "errors 0 warnings 0" "$(head -1 report | cut -d' ' -f1-4)"
    assertTrue "EXT_lights_image_based used" "grep -q 'UNSUPPORTED_EXTENSION /extensionsUsed/0' report"
    # The coefficients, through Babylon.js's loader and shader, are texkit's
    # SH irradiance (E/pi) everywhere.
    "$T" sky.exr --width 16 -o e.exr
    node "$TEXKIT_SOURCE/tests/node/babylon-irradiance.mjs" b/ibl.gltf 16 8 >js.txt
    exr_texels e.exr >tk.txt
    worst=$(worst_relative js.txt tk.txt)
    assertTrue "Babylon.js's irradiance: $worst" "near $(echo "$worst" | cut -d' ' -f1) 0 1e-5"
    # Level 0: the environment on three.js's cube (the gl cube mirrored in
    # x: Babylon.js's scene is; gpu.sh samples it as Babylon.js does), face
    # by face in the extension's order, flipped; level 1 the GGX at the
    # spec's even roughness 0.5 (not Filament's 0.29 of specular.ktx2); to
    # RGBD's step (1.1 / 255 / the brightest channel's gamma value: 0.8% on
    # this sky). The same light whichever --convention the bundle's cubes.
    # (The lat-long read as gl and threejs place texels alike, as
    # latlong2cube --convention threejs does.)
    rm -r b
    "$T" --bundle b --size 16 --min-size 4 --roughness-mapping filament --convention gl sky.exr
    "$T" --bundle b2 --size 16 --min-size 4 --roughness-mapping filament --convention threejs sky.exr
    "$TEXKIT_BIN/latlong2cube" sky.exr --convention threejs --size 16 --face-names px -o 'sky_%.exr'
    "$T" sky.exr --ggx 0.5 --layout vstrip --convention threejs --size 8 --face-names px -o 'g_%.exr'
    for face in px nx py ny pz nz; do
        exr_texels sky_$face.exr >want.txt
        rgbd_texels b/specular_0_$face.png >got.txt
        worst=$(worst_relative got.txt want.txt)
        assertEquals "level 0 $face: every texel" "256" "$(echo "$worst" | cut -d' ' -f2)"
        assertTrue "level 0 $face: $worst" "near $(echo "$worst" | cut -d' ' -f1) 0 0.01"
        rgbd_texels b2/specular_0_$face.png >got2.txt
        assertTrue "level 0 $face: the same from threejs cubes" "cmp -s got.txt got2.txt"
        exr_texels g_$face.exr >want.txt
        rgbd_texels b/specular_1_$face.png >got.txt
        worst=$(worst_relative got.txt want.txt)
        assertTrue "level 1 $face: $worst" "near $(echo "$worst" | cut -d' ' -f1) 0 0.01"
    done
    refused_untouched diffuse-convolve "$T" --bundle b3 --size 24 sky.exr
    assert_stderr_contains "power of two"
    # --no-gltf: the rest, at any size.
    run "$T" --bundle b4 --size 24 --min-size 6 --no-gltf sky.exr
    assert_rc 0 "--no-gltf"
    assertEquals "no glTF light" "dfg.ktx2 irradiance.ktx2 sh.txt sh_filament.txt sh_threejs.json skybox.ktx2 specular.ktx2" \
        "$(ls b4 | tr '\n' ' ' | sed 's/ $//')"
    refused_untouched diffuse-convolve "$T" --no-gltf sky.exr -o x.exr
}

test_dfg_tables_in_every_container() {
    # The numbers are the unit tests' (Dfg.*, against two independent
    # integrations); here what each file holds and the usage rules.
    for m in karis filament filament-multiscatter; do
        run "$T" --dfg $m --size 16 -o $m.exr
        assert_rc 0 "--dfg $m"
        assertTrue "$m: 16x16, R and G" "iinfo -v $m.exr | grep -q '16 x *16, 2 channel, float'"
        assertTrue "$m: named" "iinfo -v $m.exr | grep -q 'texkit:dfg: \"$m\"'"
    done
    # Schlick-Smith and Filament's height-correlated V differ; the
    # multiscatter table's second channel is the whole albedo, its first
    # Filament's bias.
    assertFalse "karis is not filament" "oiiotool karis.exr filament.exr --diff >/dev/null 2>&1"
    oiiotool filament.exr --ch G -o bias.exr
    oiiotool filament-multiscatter.exr --ch R -o ms_bias.exr
    assertTrue "multiscatter R = filament G" "oiiotool bias.exr ms_bias.exr --fail 1e-6 --diff >/dev/null"
    # 16-bit PNG: R, G and B = 0, the same numbers to 1/65535.
    run "$T" --dfg filament --size 16 -o f.png
    assert_rc 0 "--dfg to PNG"
    assertTrue "16-bit RGB" "iinfo -v f.png | grep -q '3 channel, uint16'"
    oiiotool f.png --ch R,G -d float -o f_rg.exr
    assertTrue "PNG = EXR to 16 bits" "oiiotool f_rg.exr filament.exr --fail 1e-5 --diff >/dev/null"
    run "$T" --dfg filament --size 16 -o f.ktx2
    assert_rc 0 "--dfg to KTX2"
    node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" f.ktx2 >info 2>&1
    assertEquals "rg16f (VK_FORMAT_R16G16_SFLOAT)" "vkFormat 83" "$(grep '^vkFormat ' info)"
    make_latlong ll.exr 16
    refused_untouched diffuse-convolve "$T" --dfg filament ll.exr -o x.exr
    refused_untouched diffuse-convolve "$T" --dfg beckmann -o x.exr
    refused_untouched diffuse-convolve "$T" --dfg karis --ggx 0.5 -o x.exr
}

test_dfg_is_close_to_cmgens() {
    command -v cmgen >/dev/null || startSkipping
    # cmgen sums 1024 Hammersley samples per texel into half floats: its
    # tables are within a few 1e-4 on average (up to 0.014 at grazing n.v,
    # where 1024 samples are too few; texkit agrees there with 4M samples).
    for m in "" -multiscatter; do
        cmgen --quiet --size=32 --ibl-dfg=cm.exr ${m:+--ibl-dfg$m} >/dev/null 2>&1
        oiiotool cm.exr --ch R,G -d float -o cm_rg.exr
        run "$T" --dfg filament$m --size 32 -o tk.exr
        mean=$(oiiotool tk.exr cm_rg.exr --diff 2>&1 | sed -n 's/^ *Mean error = *//p')
        assertTrue "filament$m: mean difference $mean" "near $mean 0 1.5e-3"
    done
}

# As in latlong2cube, an output name with % is six faces: no --layout needed.
test_a_percent_output_writes_six_faces() {
    make_latlong ll.exr 64
    run "$T" ll.exr -o 'x_%.exr' --size 8
    assert_rc 0 "-o x_%.exr"
    assertEquals "six faces" "6" "$(ls x_*.exr | wc -l)"
}

test_ggx_is_within_its_tolerance_of_the_exact_integral() {
    # A sky with a sun 1000 times brighter: --mips's levels and --ggx
    # against --method exact (every texel summed): within 2 * --tolerance
    # of it at every texel (the stated bound), 0.5% on average.
    oiiotool --pattern "fill:top=0.2,0.4,0.9:bottom=0.3,0.25,0.2" 128x64 3 -d float -o sky0.exr
    oiiotool --pattern constant:color=1000,900,700 3x3 3 -d float -o sun.exr
    oiiotool sun.exr sky0.exr --paste +40+16 -o sky.exr
    "$T" --mips --layout vstrip --size 16 sky.exr -o tree.exr || fail "--mips"
    "$T" --mips --layout vstrip --size 16 --method exact sky.exr -o exact.exr || fail "exact"
    for level in 1 2 3 4; do
        stats=$(oiiotool exact.exr --selectmip $level tree.exr --selectmip $level --sub --abs \
            exact.exr --selectmip $level --div --printstats 2>&1)
        max=$(echo "$stats" | sed -n 's/.*Stats Max: *//p' | tr ' ' '\n' | sort -g | tail -1)
        avg=$(echo "$stats" | sed -n 's/.*Stats Avg: *//p' | tr ' ' '\n' | sort -g | tail -1)
        assertTrue "level $level: max $max <= 0.02" "awk 'BEGIN { exit !($max <= 0.02) }'"
        assertTrue "level $level: mean $avg <= 0.005" "awk 'BEGIN { exit !($avg <= 0.005) }'"
    done
    "$T" --ggx 0.3 --tolerance 0 sky.exr -o t0.exr --width 32 || fail "--tolerance 0"
    "$T" --ggx 0.3 --method exact sky.exr -o e0.exr --width 32 || fail "--method exact"
    max=$(oiiotool e0.exr t0.exr --sub --abs e0.exr --div --printstats 2>&1 \
        | sed -n 's/.*Stats Max: *//p' | tr ' ' '\n' | sort -g | tail -1)
    assertTrue "--tolerance 0 is the texel sum: $max" "awk 'BEGIN { exit !($max <= 1e-5) }'"
}

test_method_tree_is_within_its_tolerance_of_exact_irradiance() {
    # The same sky and sun: --method tree's irradiance against --method
    # exact's within --tolerance (relative to the summed channels; the sun
    # makes the horizon's nodes matter), a white map white, --phong refused.
    oiiotool --pattern "fill:top=0.2,0.4,0.9:bottom=0.3,0.25,0.2" 128x64 3 -d float -o sky0.exr
    oiiotool --pattern constant:color=1000,900,700 3x3 3 -d float -o sun.exr
    oiiotool sun.exr sky0.exr --paste +40+16 -o sky.exr
    "$T" --method exact --width 32 sky.exr -o exact.exr || fail "exact"
    for tol in 0.01 0.001 0; do
        "$T" --method tree --tolerance $tol --width 32 sky.exr -o tree.exr || fail "tree"
        # |tree - exact| / (exact's r + g + b), the largest over texels and channels
        worst=$(oiiotool tree.exr exact.exr --sub --abs exact.exr --chsum --ch 0,0,0 --div \
            --printstats 2>&1 | sed -n 's/.*Stats Max: *//p' | tr ' ' '\n' | sort -g | tail -1)
        bound=$(awk -v t=$tol 'BEGIN { print (t > 0 ? t : 1e-6) }')
        assertTrue "tolerance $tol: worst $worst" "awk 'BEGIN { exit !($worst <= $bound) }'"
    done
    oiiotool --pattern constant:color=0.7,0.7,0.7 256x128 3 -d float -o white.exr
    "$T" --method tree white.exr -o w.exr --width 32 || fail "white"
    lo=$(oiiotool w.exr --printstats | sed -n 's/^ *Stats Min: *\([^ ]*\).*/\1/p')
    assertTrue "white stays white: $lo" "awk 'BEGIN { exit !($lo > 0.7 * 0.99) }'"
    snapshot
    run "$T" --method tree --phong 10 sky.exr -o p.exr
    assert_clean_failure 2 diffuse-convolve
    assert_stderr_contains "--method tree is for irradiance and GGX"
}

test_verbose_names_the_method_really_used() {
    make_latlong ll.exr 64
    run "$T" -v --ggx 0.5 --width 16 ll.exr -o g.exr
    assert_rc 0 "-v --ggx"
    assert_stderr_contains "GGX at roughness 0.5 (within 0.01 of the exact integral)"
    assertFalse "no SH for GGX" "grep -q 'SH' '$CAP/err'"
    run "$T" -v --ggx 0.5 --method exact --tolerance 0.003 --width 16 ll.exr -o g.exr
    assert_stderr_contains "GGX at roughness 0.5 (the exact integral)"
    run "$T" -v ll.exr -o d.exr
    assert_stderr_contains "irradiance by SH of order 2"
    run "$T" -v --method exact ll.exr -o e.exr
    assert_stderr_contains "irradiance (exact integral)"
}

# -v: one line per file written, text files too, in the order things
# happen ("input layout" came after "wrote").
test_verbose_names_every_file_in_order() {
    make_latlong ll.exr 64
    run "$T" ll.exr -o d.exr --sh-out sh.txt --width 32 -v
    assert_rc 0 "-v"
    order=$(stderr_text | sed -n 's/^diffuse-convolve: \(reading\|input layout\|wrote d.exr\|wrote sh.txt\).*/\1/p' |
        tr '\n' ,)
    assertEquals "order of -v lines" "reading,input layout,wrote d.exr,wrote sh.txt," "$order"
}

run_shunit2
