#!/bin/sh
# gltf2ktx2: glTF assets whose material images become KHR_texture_basisu
# KTX2s, read back as a web page reads them (three.js's GLTFLoader with
# Basis Universal's transcoder, tests/node/gltf-three.mjs), checked by
# Khronos's glTF Validator, and the command-line contract of a tool whose
# input and output are glTF assets.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/gltf2ktx2"
NODE_DIR="$TEXKIT_SOURCE/tests/node"

oneTimeSetUp() {
    [ -d "$NODE_DIR/node_modules/three" ] && [ -d "$NODE_DIR/node_modules/gltf-validator" ] \
        || { echo "tests/node has no three or gltf-validator: run scripts/install-deps.sh" >&2; exit 1; }
}

# The four maps of the test box: a base colour whose corners differ (a flip
# or a swap of channels shows), a normal map from a smooth bump, an ORM
# map, an emissive JPEG; every size a multiple of 4 but the base's with
# `odd`.
make_maps() {
    size=128x64
    [ "${1:-}" = odd ] && size=130x66
    oiiotool --pattern "fill:topleft=0.9,0.2,0.1:topright=0.1,0.8,0.2:bottomleft=0.1,0.2,0.9:bottomright=0.9,0.9,0.2" \
        $size 3 -d uint8 -o base.png
    oiiotool --pattern "fill:topleft=0:topright=1:bottomleft=0.5:bottomright=0.2" 64x64 1 -d float \
        -o height.exr
    "$TEXKIT_BIN/bump2normal" height.exr --scale 8 -d uint8 -o normal.png 2>/dev/null
    oiiotool --pattern "fill:topleft=1,0.2,0:topright=0.6,0.9,1:bottomleft=0.3,0.5,0.2:bottomright=0.8,0.1,0.6" \
        64x64 3 -d uint8 -o orm.png
    oiiotool --pattern "fill:topleft=0,0,0:topright=1,0.6,0.2:bottomleft=0.2,0.6,1:bottomright=1,1,1" \
        32x32 3 -d uint8 -o emissive.jpg
    rm -f height.exr
}
# make_box OUT [options]: tests/node/gltf-box.mjs over the four maps.
make_box() {
    _out=$1; shift
    node "$NODE_DIR/gltf-box.mjs" "$_out" base.png normal.png orm.png emissive.jpg "$@"
}
# three FILE: what three.js's GLTFLoader loads (one line per material map,
# level 0 of each KTX2 as DIR/MATERIAL-MAP.ppm and -alpha.pgm in three/).
three() {
    rm -rf three && mkdir three
    node "$NODE_DIR/gltf-three.mjs" "$1" three >"$CAP/three" 2>"$CAP/threeerr" || {
        fail "three.js cannot load $1: $(cat "$CAP/threeerr")"
        return 1
    }
}
three_line() { # MATERIAL MAP: the rest of its line
    sed -n "s/^$1 $2 //p" "$CAP/three"
}
# json FILE EXPR: a JavaScript expression over the asset's JSON `j`.
json() {
    node -e "const b = require('fs').readFileSync('$1');
        const j = b.readUInt32LE(0) === 0x46546c67
            ? JSON.parse(b.subarray(20, 20 + b.readUInt32LE(12)).toString()) : JSON.parse(b);
        console.log(JSON.stringify($2))"
}
# psnr A B: OpenImageIO's PSNR over the channels given as A and B.
psnr() {
    oiiotool "$1" "$2" --diff 2>&1 | sed -n 's/^ *Peak SNR = *//p'
}
at_least() { # VALUE FLOOR WHAT
    assertTrue "$3: $1 dB, floor $2" "awk 'BEGIN { exit !(\"$1\" + 0 >= $2) }'"
}
# validate FILE: the glTF Validator's errors 0, and no warning but the two
# it gives every KTX2 image: 2.0.0-dev.3.10, the newest release, does not
# know KHR_texture_basisu (KhronosGroup/glTF-Validator#177), so it calls
# image/ktx2 a MIME type not in glTF's list and the image unrecognised.
validate() {
    node "$NODE_DIR/gltf-validate.mjs" "$1" >"$CAP/valid" 2>&1 || { fail "validator: $(cat "$CAP/valid")"; return; }
    assertTrue "$1: no errors: $(cat "$CAP/valid")" "grep -q '^errors 0 ' '$CAP/valid'"
    other=$(grep '^warning' "$CAP/valid" \
        | grep -v -e "^warning VALUE_NOT_IN_LIST /images/[0-9]*/mimeType Invalid value 'image/ktx2'" \
                  -e '^warning IMAGE_UNRECOGNIZED_FORMAT /images/[0-9]* ')
    assertEquals "$1: warnings other than the validator's missing KTX2 support" "" "$other"
    ktx2=$(json "$1" "j.images.filter((i) => i.mimeType === 'image/ktx2').map((i) => j.images.indexOf(i)).join(' ')")
    for w in $(grep '^warning' "$CAP/valid" | sed 's|.* /images/\([0-9]*\).*|\1|'); do
        case " $(echo "$ktx2" | tr -d '"') " in *" $w "*) ;; *) fail "$1: a warning on images[$w], not a KTX2" ;; esac
    done
}

test_every_map_loads_in_threejs_as_its_use_needs() {
    make_maps
    make_box box.gltf
    validate box.gltf
    run "$T" box.gltf -o box.glb
    assert_rc 0 "gltf2ktx2 box.gltf -o box.glb"
    validate box.glb
    three box.glb || return
    # Base colour and emissive sRGB, the rest linear data with unspecified
    # primaries; the normal map in UASTC's normal mode (RGBA); every map
    # UASTC (vkFormat 0, colour model 166) with zstd and all its levels.
    assertEquals "base colour" "128x64 levels 8 srgb ktx2 vkformat 0 model 166 channel 0 transfer 2 primaries 1 zstd 1" \
        "$(three_line front map)"
    assertEquals "emissive" "32x32 levels 6 srgb ktx2 vkformat 0 model 166 channel 0 transfer 2 primaries 1 zstd 1" \
        "$(three_line front emissiveMap)"
    assertEquals "normal map" "64x64 levels 7 none ktx2 vkformat 0 model 166 channel 3 transfer 1 primaries 0 zstd 1" \
        "$(three_line front normalMap)"
    for m in aoMap roughnessMap metalnessMap; do
        assertEquals "$m" "64x64 levels 7 none ktx2 vkformat 0 model 166 channel 0 transfer 1 primaries 0 zstd 1" \
            "$(three_line front $m)"
    done
    assertEquals "the second material's base colour" "$(three_line front map)" "$(three_line back map)"
    # The texels three.js gets are the maps' (UASTC's error only; a flip,
    # a channel swap or a colour conversion of data would cost 20 dB).
    at_least "$(psnr base.png three/front-map.ppm)" 38 "base colour"
    at_least "$(psnr orm.png three/front-aoMap.ppm)" 38 "ORM"
    at_least "$(psnr emissive.jpg three/front-emissiveMap.ppm)" 38 "emissive"
    oiiotool normal.png --ch R -o nx.png
    oiiotool normal.png --ch G -o ny.png
    oiiotool three/front-normalMap.ppm --ch R -o tx.png
    at_least "$(psnr nx.png tx.png)" 38 "normal x (in RGB)"
    at_least "$(psnr ny.png three/front-normalMap-alpha.pgm)" 38 "normal y (in alpha)"
    # Each image converted once: base colour (two textures) and ORM (two
    # uses) have one KTX2 each; the four PNG/JPEG stay as the fallback.
    assertEquals "images" '"image/png image/png image/png image/jpeg image/ktx2 image/ktx2 image/ktx2 image/ktx2"' \
        "$(json box.glb "j.images.map((i) => i.mimeType).join(' ')")"
    assertEquals "each texture's KTX2 and fallback" '"0>4 1>5 2>6 3>7 0>4"' \
        "$(json box.glb "j.textures.map((t) => t.source + '>' + t.extensions.KHR_texture_basisu.source).join(' ')")"
    assertEquals "extensionsUsed" '["KHR_texture_basisu"]' "$(json box.glb "j.extensionsUsed")"
    assertEquals "not required with a fallback" 'undefined' "$(json box.glb "j.extensionsRequired")"
}

test_rdo_makes_the_web_glb_smaller_and_loadable() {
    # --rdo on every image: a smaller GLB that validates and loads in
    # three.js with the maps' texels still close (the synthetic maps here
    # are grainy: --rdo=4 to make it act).
    make_maps
    make_box box.glb
    run "$T" box.glb --no-fallback -o plain.glb
    assert_rc 0 "gltf2ktx2 --no-fallback"
    run "$T" box.glb --no-fallback --rdo=4 -o rdo.glb
    assert_rc 0 "gltf2ktx2 --no-fallback --rdo=4"
    assertTrue "$(wc -c <rdo.glb) bytes, under $(wc -c <plain.glb)" "[ $(wc -c <rdo.glb) -lt $(wc -c <plain.glb) ]"
    validate rdo.glb
    three rdo.glb || return
    at_least "$(psnr base.png three/front-map.ppm)" 30 "base colour"
    at_least "$(psnr orm.png three/front-aoMap.ppm)" 30 "ORM"
}

test_normal_rgb_and_no_fallback() {
    make_maps
    make_box box.glb
    run "$T" box.glb --no-fallback --normal-rgb -o web.glb
    assert_rc 0 "gltf2ktx2 --no-fallback --normal-rgb"
    validate web.glb
    three web.glb || return
    assertEquals "normal map as RGB" "64x64 levels 7 none ktx2 vkformat 0 model 166 channel 0 transfer 1 primaries 0 zstd 1" \
        "$(three_line front normalMap)"
    at_least "$(psnr normal.png three/front-normalMap.ppm)" 38 "normal xyz (RGB)"
    assertEquals "every image a KTX2, in place" '"image/ktx2 image/ktx2 image/ktx2 image/ktx2"' \
        "$(json web.glb "j.images.map((i) => i.mimeType).join(' ')")"
    assertEquals "no fallback source" '"_0 _1 _2 _3 _0"' \
        "$(json web.glb "j.textures.map((t) => (t.source ?? '_') + t.extensions.KHR_texture_basisu.source).join(' ')")"
    assertEquals "required" '["KHR_texture_basisu"]' "$(json web.glb "j.extensionsRequired")"
    # The PNGs' bytes are gone with them: the asset is its mesh and KTX2s.
    "$T" box.glb -o fallback.glb && "$T" box.glb -o kept.glb --no-fallback
    png=$(($(wc -c <base.png) + $(wc -c <normal.png) + $(wc -c <orm.png) + $(wc -c <emissive.jpg)))
    assertTrue "the fallback costs at least the PNG/JPEG bytes" \
        "[ $(($(wc -c <fallback.glb) - $(wc -c <kept.glb))) -ge $png ]"
}

test_sizes_become_multiples_of_4() {
    make_maps odd
    make_box box.glb
    run "$T" box.glb -o out.glb -v
    assert_rc 0 "gltf2ktx2 on a 130x66 base colour"
    assert_stderr_contains "resizing 130x66 to 132x68 (mult4)"
    three out.glb || return
    assertEquals "base colour" "132x68 levels 8 srgb" "$(three_line front map | cut -d' ' -f1-4)"
    run "$T" box.glb -o pow2.glb --resize pow2
    three pow2.glb || return
    assertEquals "--resize pow2 (up, as maketx)" "256x128 levels 9 srgb" "$(three_line front map | cut -d' ' -f1-4)"
    refused_untouched gltf2ktx2 "$T" box.glb -o x.glb --resize 100x100
}

# External files, data URIs, a GLB, standard input and output: one asset,
# the same bytes out.
test_every_way_in_and_out_gives_the_same_asset() {
    make_maps
    mkdir maps
    cp base.png normal.png orm.png emissive.jpg maps/
    (cd maps && node "$NODE_DIR/gltf-box.mjs" ../files.gltf base.png normal.png orm.png emissive.jpg)
    make_box uris.gltf --data-uris
    make_box embedded.gltf --embed
    make_box box.glb
    "$T" box.glb -o ref.glb 2>"$CAP/err" || fail "box.glb: $(stderr_text)"
    three ref.glb || return
    mv three ref && cp "$CAP/three" ref.lines
    assertTrue "an embedded .gltf gives the GLB's bytes" \
        "'$T' embedded.gltf -o out.glb && cmp -s ref.glb out.glb"
    # (Images that were files or data URIs are embedded after the KTX2s:
    # other bytes, the same textures.)
    for f in files.gltf uris.gltf; do
        run "$T" $f -o out.glb
        assert_rc 0 "gltf2ktx2 $f"
        three out.glb || continue
        assertEquals "$f: what three.js loads" "$(cat ref.lines)" "$(cat "$CAP/three")"
        for p in ref/*; do
            assertTrue "$f: $p" "cmp -s $p three/${p#ref/}"
        done
        validate out.glb
    done
    rm -rf ref three ref.lines
    "$T" - -o - <box.glb >piped.glb 2>"$CAP/err"
    assertEquals "- -o -: $(stderr_text)" 0 $?
    assertTrue "stdin and stdout give the same bytes" "cmp -s ref.glb piped.glb"
    # A .gltf out: its .bin beside it, loading as the GLB does.
    run "$T" box.glb -o out.gltf
    assert_rc 0 "gltf2ktx2 -o out.gltf"
    assertTrue "out.bin written" "[ -s out.bin ]"
    assertEquals "the .gltf names its .bin" '"out.bin"' "$(json out.gltf "j.buffers[0].uri")"
    validate out.gltf
    assertEquals "the .bin is the GLB's BIN chunk" \
        "$(tail -c "$(wc -c <out.bin)" ref.glb | cksum)" "$(cksum <out.bin)"
    # Standard input has no folder for the files a .gltf names.
    run_stdin files.gltf "$T" - -o x.glb
    assert_rc 1 "gltf2ktx2 - with external files"
    assert_stderr_contains "came on standard input"
    refused_untouched gltf2ktx2 "$T" box.glb -o - --format gltf
}

test_same_bytes_for_any_thread_count() {
    make_maps
    make_box box.glb
    "$T" box.glb -o t1.glb --threads 1 && "$T" box.glb -o t2.glb --threads 2 \
        && "$T" box.glb -o t0.glb --quality best --threads 2 && "$T" box.glb -o t3.glb --quality best --threads 1
    assertTrue "--threads 1 and 2" "cmp -s t1.glb t2.glb"
    assertTrue "--quality best, --threads 1 and 2" "cmp -s t0.glb t3.glb"
    "$T" box.glb -o z0.glb --no-zstd
    "$T" box.glb -o z9.glb --zstd=9
    three z0.glb || return
    assertEquals "--no-zstd" "zstd 0" "$(three_line front map | sed 's/.* zstd/zstd/')"
    assertTrue "--zstd=9 another file" "! cmp -s z9.glb t1.glb"
}

test_an_image_used_as_colour_and_data_is_refused() {
    make_maps
    make_box box.glb --conflict
    snapshot
    run "$T" box.glb -o out.glb
    assert_clean_failure 1 gltf2ktx2
    assert_stderr_contains "gltf2ktx2: box.glb: images[0] is sampled as colour (sRGB) (/materials/0/pbrMetallicRoughness/baseColorTexture) and as data (/materials/1/occlusionTexture)"
}

# Damaged and hostile assets: each a clean exit 1 naming the file, nothing
# written, the input untouched.
test_damaged_assets_are_refused() {
    make_maps
    make_box box.glb
    make_box box.gltf
    n=$(wc -c <box.glb)
    head -c 100 box.glb >cut.glb
    head -c 16 box.glb >header.glb
    # Version 1, a JSON chunk longer than the file, a length past the end.
    { head -c 4 box.glb; printf '\001\000\000\000'; tail -c +9 box.glb; } >version1.glb
    { head -c 12 box.glb; printf '\377\377\377\000'; tail -c +17 box.glb; } >longjson.glb
    { head -c 8 box.glb; printf '\377\377\377\177'; tail -c +13 box.glb; } >longfile.glb
    sed 's/"byteLength": 1224/"byteLength": 99999/' box.gltf >shortbin.gltf
    sed 's/"byteOffset": 1152/"byteOffset": 11520/' box.gltf >pastview.gltf
    sed 's/"source": 3/"source": 30/' box.gltf >badindex.gltf
    sed 's/"source": 3/"source": -3/' box.gltf >negindex.gltf
    sed 's/"source": 3/"source": 3.5/' box.gltf >fracindex.gltf
    sed 's/"uri": "emissive.jpg"/"uri": "missing.jpg"/' box.gltf >missing.gltf
    sed 's|"uri": "emissive.jpg"|"uri": "http://example.com/e.jpg"|' box.gltf >url.gltf
    sed 's|"uri": "emissive.jpg"|"uri": "data:image/jpeg;base64,@@@"|' box.gltf >base64.gltf
    sed 's/"version": "2.0"/"version": "1.0"/' box.gltf >v1.gltf
    sed 's/"asset"/"assets"/' box.gltf >noasset.gltf
    head -c 2000 box.gltf >cut.gltf
    make_png_bomb bomb.png
    sed 's/"uri": "emissive.jpg"/"uri": "bomb.png"/' box.gltf >bomb.gltf
    printf 'this is text, not a glTF\n' >text.gltf
    : >empty.glb
    { printf '{"asset":{"version":"2.0"},"extras":'; i=0; while [ $i -lt 200 ]; do printf '['; i=$((i + 1)); done
      i=0; while [ $i -lt 200 ]; do printf ']'; i=$((i + 1)); done; printf '}'; } >deep.gltf
    sed 's/"extensionsUsed"/"x"/; s/^{/{"extensionsUsed":["EXT_meshopt_compression"],/' box.gltf >meshopt.gltf
    # Bytes that would drive a terminal where the JSON parser stops.
    printf '{"asset":{"version":"2.0"},\377\033[2J}' >escape.gltf
    sums=$(cksum ./*)
    snapshot
    for f in cut.glb header.glb version1.glb longjson.glb longfile.glb shortbin.gltf pastview.gltf \
        badindex.gltf negindex.gltf fracindex.gltf missing.gltf url.gltf base64.gltf v1.gltf noasset.gltf \
        cut.gltf bomb.gltf text.gltf empty.glb deep.gltf meshopt.gltf escape.gltf; do
        run "$T" "$f" -o out.glb
        assert_clean_failure 1 gltf2ktx2
        assertTrue "$f: names the file: $(stderr_text)" "grep -q '^gltf2ktx2: [a-z0-9./]*$f\\|^gltf2ktx2: [a-z]*\\.\\(png\\|jpg\\)' '$CAP/err'"
    done
    run "$T" escape.gltf -o out.glb
    assertFalse "no control or non-UTF-8 byte reaches stderr: $(od -c "$CAP/err" | head -3)" \
        "LC_ALL=C grep -q '[[:cntrl:]]\|[^[:print:][:space:]]' '$CAP/err'"
    assertEquals "inputs untouched" "$sums" "$(cksum ./*)"
    assertEquals "the GLB itself is fine" 0 "$("$T" box.glb -o ok.glb 2>/dev/null; echo $?)"
    rm -f ok.glb
    : "$n"
}

# The contract every texkit tool keeps (tests/cli/contract.sh), for glTF
# assets in and out.
test_command_line_contract() {
    make_maps
    make_box box.glb
    run "$T"
    assert_rc 2 "no arguments"
    assert_stderr_contains "usage: gltf2ktx2"
    run "$T" --help
    assert_rc 0 "--help"
    assertTrue "help lists -o" "grep -q -- '--output' '$CAP/out'"
    run "$T" --version
    assertTrue "version line" "grep -q '^gltf2ktx2 (texkit) [0-9]' '$CAP/out'"
    snapshot
    run "$T" missing.glb -o out.glb
    assert_clean_failure 1 gltf2ktx2
    assert_stderr_contains "gltf2ktx2: missing.glb: "
    refused_untouched gltf2ktx2 "$T" box.glb -o box.glb
    refused_untouched gltf2ktx2 "$T" box.glb
    refused_untouched gltf2ktx2 "$T" box.glb -o out.glb --gpu-format bc7
    refused_untouched gltf2ktx2 "$T" box.glb -o out.glb --format exr
    refused_untouched gltf2ktx2 "$T" box.glb -o out.glb --zstd=30
    refused_untouched gltf2ktx2 "$T" box.glb -o out.glb --no-such-option
    echo old >out.glb
    run "$T" missing.glb -o out.glb
    assertEquals "a failure keeps the old output" old "$(cat out.glb)"
    run "$T" box.glb -o out.glb
    assert_rc 0 "box.glb -o out.glb"
    assertEquals "replaced, nothing else left" "box.glb
out.glb" "$(ls -A | grep -v '\.png$\|\.jpg$')"
    # A .gltf out whose .bin is the input's buffer would destroy it.
    make_box in.gltf
    cp in.bin keep.bin
    refused_untouched gltf2ktx2 "$T" in.gltf -o ./in.gltf
    assertTrue "in.bin untouched" "cmp -s in.bin keep.bin"
}

run_shunit2
