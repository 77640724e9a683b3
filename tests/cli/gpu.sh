#!/bin/sh
# KTX2 and DDS from every tool, read back by independent readers: ktx-parse
# (npm, tests/node) for KTX2, OpenImageIO's DDS reader (and nvtt's nvddsinfo
# for the DX10 headers OpenImageIO 2.4 does not take) for DDS; the cube
# faces against the OpenGL specification's table; ASTC against the astcenc
# command at the same settings.
. "$(dirname "$0")/lib.sh"
B="$TEXKIT_BIN"
NODE_DIR="$TEXKIT_SOURCE/tests/node"

# ktx2 FILE [LEVEL FACE OUT]: what ktx-parse reads, a "name value" line each.
ktx2() {
    node "$NODE_DIR/ktx2-info.mjs" "$@" >"$CAP/ktx2" 2>"$CAP/ktx2err" || {
        fail "ktx-parse cannot read $1: $(cat "$CAP/ktx2err")"
        return 1
    }
}
# ktx2_is NAME VALUE: a line of the last ktx2 call.
ktx2_is() {
    assertEquals "$1" "$2" "$(sed -n "s/^$1 //p" "$CAP/ktx2")"
}

oneTimeSetUp() {
    [ -d "$NODE_DIR/node_modules/ktx-parse" ] \
        || { echo "tests/node has no ktx-parse: run scripts/install-deps.sh" >&2; exit 1; }
}

# texkit reads back what it writes, with its own reader: an rgba8 texture
# through KTX2 and DDS gives the same EXR as the PNG it was made from, and
# texrender takes a BC7 DDS as its texture.
test_texkit_reads_back_its_ktx2_and_dds() {
    oiiotool --pattern noise 32x32 4 -d uint8 -o in.png
    "$B/mkmip" in.png --nomipmap -d float --colorspace linear -o direct.exr
    for e in ktx2 dds; do
        run "$B/mkmip" in.png -o "t.$e" --gpu-format rgba8 --colorspace linear
        assert_rc 0 "mkmip -o t.$e"
        run "$B/mkmip" "t.$e" --nomipmap -d float -o "back_$e.exr"
        assert_rc 0 "mkmip t.$e"
        assertTrue "t.$e level 0 reads back exactly" "idiff -q -fail 1e-6 direct.exr back_$e.exr"
    done
    run "$B/mkmip" in.png -o tex.dds --gpu-format bc7
    run "$B/texrender" tex.dds --object sphere --size 32x32 -o sphere.exr
    assert_rc 0 "texrender tex.dds"
}

# byte_mean FILE STRIDE CHANNEL: the mean of every STRIDE-th byte from
# CHANNEL on (a level of 8-bit texels), in code values.
byte_mean() {
    od -An -v -tu1 "$1" | awk -v s="$2" -v c="$3" \
        '{ for (i = 1; i <= NF; ++i) { if (k % s == c) { t += $i; n++ } k++ } } END { printf "%.3f", t / n }'
}
# close_to A B TOL: |A - B| <= TOL.
close_to() {
    awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; exit !(d <= t && -d <= t) }'
}

# Data maps are stored as they are (README, "Colour and data"): an untagged
# one-channel map (roughness) through BC4 and r8, KTX2 and DDS, and an ORM
# map with --data, with an OCIO data space or with a linear --gpu-format,
# keep the box-filtered code values at every level (within 0.5/255): the
# roughness's level-0 mean fell from 15 to 1.7 (of 255) as sRGB -> linear.
# KTX2 says linear transfer and unspecified primaries for them.
test_data_maps_are_stored_as_they_are() {
    oiiotool --pattern noise:type=uniform:min=0:max=0.12 64x64 1 -d uint8 -o rough.png
    m0=$(oiiotool --stats rough.png | sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p')
    run "$B/mkmip" rough.png -o rough.ktx2 --gpu-format r8
    assert_rc 0 "roughness to r8"
    for l in 0 2 4 6; do
        ktx2 rough.ktx2 $l 0 level.bin || return
        m=$(byte_mean level.bin 1 0)
        assertTrue "r8 level $l mean $m, the codes' $m0" "close_to $m $m0 0.5"
    done
    ktx2_is transferFunction 1
    ktx2_is colorPrimaries 0
    run "$B/mkmip" rough.png -o rough.dds
    assert_rc 0 "roughness to DDS"
    for l in 0 3 6; do
        oiiotool rough.dds --selectmip $l --ch 0 -d uint8 -o level.png
        m=$(oiiotool --stats level.png | sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p')
        assertTrue "BC4 DDS level $l mean $m (by OpenImageIO), the codes' $m0" "close_to $m $m0 0.5"
    done
    run "$B/mkmip" rough.png -o rough_bc4.ktx2 -v
    assert_stderr_contains "format bc4"
    "$B/mkmip" rough_bc4.ktx2 --nomipmap -d uint8 -o back.tif
    m=$(oiiotool --stats back.tif | sed -n 's/^ *Stats Avg: *\([^ ]*\).*/\1/p')
    assertTrue "BC4 KTX2 level 0 mean $m, the codes' $m0" "close_to $m $m0 0.5"

    oiiotool --pattern noise 64x64 3 --mulc 0.3,0.5,0.9 --addc 0.6,0.3,0.05 -d uint8 -o orm.png
    oiiotool --stats orm.png | sed -n 's/^ *Stats Avg: *//p' >codes
    printf 'ocio_profile_version: 1\nroles:\n  default: Linear\n  scene_linear: Linear\n' >c.ocio
    printf 'colorspaces:\n  - !<ColorSpace>\n    name: Linear\n    isdata: false\n' >>c.ocio
    printf '  - !<ColorSpace>\n    name: Non-Color\n    isdata: true\n' >>c.ocio
    for opts in "--data" "" "--colorconfig c.ocio --colorspace Non-Color"; do
        # shellcheck disable=SC2086
        run "$B/mkmip" orm.png -o orm.ktx2 $opts --gpu-format rgba8
        assert_rc 0 "ORM $opts"
        for l in 0 3 6; do
            ktx2 orm.ktx2 $l 0 level.bin || return
            for c in 0 1 2; do
                m=$(byte_mean level.bin 4 $c)
                want=$(awk -v c=$((c + 1)) '{ print $c }' codes)
                assertTrue "ORM $opts level $l channel $c mean $m, the codes' $want" \
                    "close_to $m $want 0.5"
            done
        done
        ktx2_is colorPrimaries 0
    done
    for opts in "--data" "--gpu-format bc7" "--colorconfig c.ocio --colorspace Non-Color" \
        "--colorspace linear"; do
        # shellcheck disable=SC2086
        run "$B/mkmip" orm.png -o orm7.ktx2 $opts -v
        assert_rc 0 "ORM $opts to BC7"
        assert_stderr_contains "KTX2 bc7,"
        ktx2 orm7.ktx2 || return
        ktx2_is transferFunction 1
        "$B/mkmip" orm7.ktx2 --nomipmap -d uint8 --data -o back.tif
        oiiotool --stats back.tif | sed -n 's/^ *Stats Avg: *//p' >got
        for c in 1 2 3; do
            assertTrue "BC7 $opts channel $c: $(cat got) against $(cat codes)" \
                "close_to $(awk -v c=$c '{ print $c }' got) $(awk -v c=$c '{ print $c }' codes) 0.5"
        done
    done
    # Colour stays colour: the same map untagged is sRGB BC7, and a
    # one-channel map tagged sRGB keeps its sRGB code values in BC4.
    run "$B/mkmip" orm.png -o c.ktx2 -v
    assert_stderr_contains "KTX2 bc7-srgb,"
    ktx2 c.ktx2 || return
    ktx2_is colorPrimaries 1
    run "$B/mkmip" rough.png --colorspace sRGB -o s.ktx2 --gpu-format r8 -v
    assert_stderr_contains "stored as they are"
}

test_mkmip_writes_the_whole_chain_both_ways() {
    make_color_png in.png 64 32
    run "$B/mkmip" in.png -o t.ktx2 -v
    assert_rc 0 "mkmip .ktx2"
    assert_stderr_contains "bc7-srgb (colour: sRGB BC7"
    ktx2 t.ktx2 || return
    ktx2_is vkFormat 146
    ktx2_is width 64
    ktx2_is height 32
    ktx2_is faces 1
    ktx2_is levels 7
    ktx2_is levelBytes 2048,512,128,32,16,16,16
    ktx2_is transferFunction 2
    ktx2_is KTXorientation rd
    ktx2_is KTXwriter "texkit $("$B/mkmip" --version | sed -n '1s/.* //p')"
    # ktx-parse's own writer gives back the very bytes: layout, alignment
    # and padding as the specification has them.
    ktx2_is rewritten true
    # DDS: linear BC1 has the legacy header OpenImageIO 2.4 reads (its
    # reader takes DX10 headers for BC4, BC5, BC6H and BC7 only).
    run "$B/mkmip" in.png --gpu-format bc1 -o t.dds
    assert_rc 0 "mkmip .dds"
    info=$(iinfo -v t.dds 2>&1)
    assertContains "OIIO reads the DDS: $info" "$info" "64x32 32x16 16x8 8x4 4x2 2x1 1x1"
    assertContains "$info" "DXT1"
    # The same job's KTX2 and DDS hold the same blocks.
    run "$B/mkmip" in.png --gpu-format bc1 -o t1.ktx2
    ktx2 t1.ktx2 0 0 level0.bin || return
    tail -c +129 t.dds | head -c 1024 >dds0.bin
    assertTrue "level 0 blocks equal" "cmp -s level0.bin dds0.bin"
}

test_dds_that_openimageio_2_4_cannot_read_has_the_headers_nvddsinfo_reads() {
    # OpenImageIO 2.4's DDS reader takes DX10 headers for BC4-BC7 only: the
    # sRGB, two-channel, float and packed-float files are read here by
    # nvtt's nvddsinfo (format, size, levels), and their texels are the
    # KTX2 file's of the same job (which ktx-parse reads).
    command -v nvddsinfo >/dev/null || { fail "nvddsinfo missing: run scripts/install-deps.sh"; return; }
    make_color_png in.png 64 32
    for job in bc1-srgb:72 bc3-srgb:78 bc7-srgb:99 rgba8-srgb:29 rg8:49 rgba16f:10 r16f:54 \
        rgba32f:2 r11g11b10f:26 rgb9e5:67; do
        f=${job%:*} dxgi=${job#*:}
        run "$B/mkmip" in.png --gpu-format "$f" -o "$f.dds"
        assert_rc 0 "$f .dds"
        info=$(nvddsinfo "$f.dds" 2>&1)
        assertContains "$f: $info" "$info" "DXGI Format: $dxgi "
        assertContains "$f: $info" "$info" "Width: 64"
        assertContains "$f: $info" "$info" "Height: 32"
        assertContains "$f: $info" "$info" "Mipmap count: 7"
        run "$B/mkmip" in.png --gpu-format "$f" -o "$f.ktx2"
        ktx2 "$f.ktx2" 0 0 "$f.level0" || return
        size=$(wc -c <"$f.level0")
        tail -c +149 "$f.dds" | head -c "$size" >"$f.dds0"
        assertTrue "$f: level 0 texels equal" "cmp -s $f.level0 $f.dds0"
    done
}

test_srgb_transfer_exactly_for_srgb_formats() {
    make_color_png in.png 16 16
    for f in rgba8 rgba8-srgb bc1 bc1-srgb bc3 bc3-srgb bc7 bc7-srgb astc-4x4 astc-4x4-srgb \
        rgba16f r11g11b10f; do
        run "$B/mkmip" in.png --gpu-format "$f" -o "$f.ktx2"
        assert_rc 0 "$f"
        ktx2 "$f.ktx2" || return
        case $f in
        *-srgb) ktx2_is transferFunction 2 ;;
        *) ktx2_is transferFunction 1 ;;
        esac
        ktx2_is rewritten true
    done
}

test_every_tool_writes_ktx2_and_dds() {
    make_latlong ll.exr 64
    make_color_png h.png 32 32
    run "$B/bump2normal" h.png -o n.ktx2 -v
    assert_rc 0 "bump2normal"
    assert_stderr_contains "bc5 (a normal map"
    ktx2 n.ktx2 && ktx2_is vkFormat 141
    run "$B/bump2normal" h.png -o n.dds
    assertContains "$(iinfo n.dds 2>&1)" "2 channel"
    run "$B/latlong2cube" ll.exr --size 16 -o c.ktx2
    assert_rc 0 "latlong2cube"
    ktx2 c.ktx2 && ktx2_is faces 6 && ktx2_is vkFormat 143 # float colour: BC6H
    run "$B/latlong2cube" ll.exr --size 16 --gpu-format bc1 -o c.dds
    assert_rc 0 "latlong2cube .dds"
    assertContains "$(iinfo -v c.dds 2>&1)" "dds:CubeMapSides"
    run "$B/diffuse-convolve" ll.exr --mips --layout vstrip --size 16 -o s.ktx2
    assert_rc 0 "diffuse-convolve --mips"
    ktx2 s.ktx2 && ktx2_is faces 6 && ktx2_is levels 5 && ktx2_is width 16
    run "$B/diffuse-convolve" ll.exr --layout vstrip --size 8 -o irr.dds
    assert_rc 0 "diffuse-convolve irradiance cube"
    run "$B/diffuse-convolve" ll.exr --width 32 -o irr.ktx2
    ktx2 irr.ktx2 && ktx2_is faces 1 && ktx2_is width 32
    run "$B/texfilter" h.png --size 32x32 -o f.ktx2
    assert_rc 0 "texfilter"
    ktx2 f.ktx2 && ktx2_is faces 1
    # Writing to a pipe: the same bytes as the file.
    run "$B/mkmip" h.png --format ktx2 -o -
    assert_rc 0 "mkmip to stdout"
    "$B/mkmip" h.png -o h.ktx2
    assertTrue "stdout holds the file's bytes" "cmp -s '$(stdout_file)' h.ktx2"
}

test_ktx1_holds_the_same_levels_as_ktx2() {
    # KTX 1 (.ktx) as an independent reader (tests/node/ktx1-info.mjs,
    # from the specification) reads it: every level's blocks byte for byte
    # the KTX2's (the same encoder), the OpenGL enums of the format, the
    # whole chain; a cube's faces in order. texkit does not read KTX 1: a
    # clear exit 1. ASTC HDR has no OpenGL name in KTX 1: a usage error.
    make_color_png h.png 32 32
    make_latlong ll.exr 64
    for case in "bc7 0x8e8c" "rgba16f 0x881a" "bc1-srgb 0x8c4c" "astc-6x6 0x93b4"; do
        set -- $case
        run "$B/mkmip" h.png --gpu-format "$1" -o t.ktx2
        run "$B/mkmip" h.png --gpu-format "$1" -o t.ktx
        assert_rc 0 "mkmip -o t.ktx ($1)"
        node "$NODE_DIR/ktx1-info.mjs" t.ktx >info 2>&1 || { fail "t.ktx ($1): $(cat info)"; continue; }
        assertEquals "$1: its OpenGL name" "glInternalFormat $2" "$(grep '^glInternalFormat ' info)"
        assertEquals "$1: the whole chain" "levels 6" "$(grep '^levels ' info)"
        for l in 0 1 2 3 4 5; do
            node "$NODE_DIR/ktx1-info.mjs" t.ktx $l 0 k1.bin raw >/dev/null
            ktx2 t.ktx2 $l 0 k2.bin || continue
            assertTrue "$1 level $l: the KTX2's blocks" "cmp -s k1.bin k2.bin"
        done
    done
    run "$B/latlong2cube" ll.exr --size 16 --gpu-format r11g11b10f -o c.ktx
    assert_rc 0 "latlong2cube -o c.ktx"
    node "$NODE_DIR/ktx1-info.mjs" c.ktx >info 2>&1 || fail "c.ktx: $(cat info)"
    assertEquals "six faces" "faces 6" "$(grep '^faces ' info)"
    run "$B/latlong2cube" ll.exr --size 16 --gpu-format rgba32f -o c.ktx2
    for face in 0 1 2 3 4 5; do
        node "$NODE_DIR/ktx1-info.mjs" c.ktx 0 $face a.bin >/dev/null
        ktx2 c.ktx2 0 $face b.bin
        e=$(node -e "const r = (f) => { const b = require('fs').readFileSync(f);
            return new Float32Array(b.buffer, b.byteOffset, b.length / 4); };
            const a = r('a.bin'), b = r('b.bin'); let m = 0;
            for (let i = 0; i < a.length; i += 4)
                for (let k = 0; k < 3; ++k) m = Math.max(m, Math.abs(a[i + k] - b[i + k]) / Math.max(1e-3, b[i + k]));
            console.log(m)")
        assertTrue "face $face: the rgba32f face to r11g11b10f's step ($e)" "awk 'BEGIN { exit !($e < 0.032) }'"
    done
    snapshot
    run "$B/mkmip" c.ktx -o x.exr
    assert_clean_failure 1 mkmip
    assert_stderr_contains "is KTX 1, which texkit writes"
    refused_untouched mkmip "$B/mkmip" h.png --gpu-format astc-4x4-hdr -o x.ktx
}

# same_texels A B [LIMIT]: A and B's texels (alpha as stored, not
# premultiplied) within LIMIT (default 0: the same code values).
same_texels() {
    oiiotool --iconfig oiio:UnassociatedAlpha 1 "$1" --iconfig oiio:UnassociatedAlpha 1 "$2" \
        --fail "${3:-0}" --diff >"$CAP/diff" 2>&1
}
# psnr_of SOURCE DECODED: OpenImageIO's RGB PSNR (alpha as stored: a
# TIFF whose alpha is 254, as a BC7 transcode's may be, is not
# premultiplied on reading).
psnr_of() {
    oiiotool --iconfig oiio:UnassociatedAlpha 1 -i:ch=R,G,B "$1" \
        --iconfig oiio:UnassociatedAlpha 1 -i:ch=R,G,B "$2" --diff 2>&1 | sed -n 's/^ *Peak SNR = *//p'
}

test_uastc_is_what_basis_universal_transcodes() {
    # UASTC (KHR_texture_basisu's payload) through Basis Universal's own
    # transcoder, the one three.js ships (tests/node/uastc-transcode.mjs):
    # blocks of all 19 modes (texkit_uastc_blocks) transcode to RGBA32
    # exactly as texkit decodes them, linear and sRGB; to ASTC 4x4 within
    # the one code value of the decoders' rounding (astcenc rounds, UASTC
    # truncates); to BC7 exactly as texkit's model of that transcode.
    [ -n "$TEXKIT_UASTC_BLOCKS" ] || { fail "no texkit_uastc_blocks"; return; }
    for space in linear srgb; do
        opt=$([ $space = srgb ] && echo srgb)
        # shellcheck disable=SC2086
        assertEquals "modes 19 blocks 1216" "$("$TEXKIT_UASTC_BLOCKS" all.ktx2 $opt bc7=model.ktx2)"
        out=$(node "$NODE_DIR/uastc-transcode.mjs" all.ktx2 all 2>&1)
        assertEquals "$space: $out" "levels 1 256x76 alpha" "$out"
        for f in all all-rgba32 all-astc all-bc7 model; do
            "$B/mkmip" $f.ktx2 --nomipmap -d uint8 -o $f.tif || fail "texkit cannot read $f.ktx2"
        done
        same_texels all.tif all-rgba32.tif
        assertTrue "$space: RGBA32 is texkit's decode: $(cat "$CAP/diff")" $?
        same_texels all.tif all-astc.tif 0.0040
        assertTrue "$space: ASTC within a code value: $(cat "$CAP/diff")" $?
        # The encoder weighs the BC7 transcode's error by texkit's model of
        # it (decode_uastc_block_as_bc7): the model is the transcoder.
        same_texels model.tif all-bc7.tif
        assertTrue "$space: BC7 is what texkit's model of the transcode says: $(cat "$CAP/diff")" $?
    done
    # A photo-like texture (gradient, noise, edges) through mkmip, with its
    # MIP chain: every level transcodes, level 0 to texkit's texels.
    oiiotool --pattern fill:topleft=0.1,0.5,0.9:topright=0.9,0.2,0.1:bottomleft=0.2,0.9,0.3:bottomright=0.6,0.1,0.7 128x64 3 \
        --pattern noise:type=gaussian:mean=0:stddev=0.04 128x64 3 --add \
        --pattern checker:width=16:height=16:color1=0,0,0:color2=0.2,0.2,0.2 128x64 3 --add \
        -d uint8 -o photo.png
    run "$B/mkmip" photo.png --gpu-format uastc-srgb -o p.ktx2
    assert_rc 0 "mkmip --gpu-format uastc-srgb"
    out=$(node "$NODE_DIR/uastc-transcode.mjs" p.ktx2 p 2>&1)
    assertEquals "$out" "levels 8 128x64 opaque" "$out"
    for f in p p-rgba32 p-bc7; do
        "$B/mkmip" $f.ktx2 --nomipmap -d uint8 -o $f.tif || fail "texkit cannot read $f.ktx2"
    done
    same_texels p.tif p-rgba32.tif
    assertTrue "RGBA32 is texkit's decode: $(cat "$CAP/diff")" $?
    # As close as texkit's own BC7 (34.3 against 34.1 dB when written).
    "$B/mkmip" photo.png --gpu-format bc7-srgb --nomipmap -o own.ktx2
    "$B/mkmip" own.ktx2 --nomipmap -d uint8 -o own.tif
    u=$(psnr_of photo.png p.tif) b=$(psnr_of photo.png p-bc7.tif) o=$(psnr_of photo.png own.tif)
    assertTrue "UASTC $u dB, BC7 $o" "awk -v u=$u -v o=$o 'BEGIN { exit !(u >= o - 0.5) }'"
    # The encoder weighs the BC7 transcode's error: within 0.5 dB of the
    # UASTC texels (34.28 against 34.31 dB when written; 1.1 dB under
    # before it did, on the forest photo).
    assertTrue "BC7 transcode $b dB within 0.5 dB of UASTC's $u" \
        "awk -v u=$u -v b=$b 'BEGIN { exit !(b >= u - 0.5) }'"
    ktx2 p.ktx2 || return
    ktx2_is vkFormat 0
    ktx2_is transferFunction 2
    # A normal map in Basis's normal-map mode: X in R, G and B, Y in alpha
    # (the DFD says RGBA), as the transcoder gives them; X and Y close to
    # the source's (this noisy map: 41.5 dB when written; BC5, two
    # channels of eight steps each, 47.6).
    oiiotool photo.png --chsum:weight=0.2126,0.7152,0.0722 -d uint8 -o height.png
    "$B/bump2normal" height.png --scale 2 -o n.png
    run "$B/mkmip" n.png --normal-map --gpu-format uastc-normal -o n.ktx2
    assert_rc 0 "mkmip --normal-map --gpu-format uastc-normal"
    out=$(node "$NODE_DIR/uastc-transcode.mjs" n.ktx2 n 2>&1)
    assertEquals "$out" "levels 8 128x64 alpha" "$out"
    "$B/mkmip" n-rgba32.ktx2 --nomipmap -d uint8 -o nb.tif
    # (Channels renamed: no alpha for OpenImageIO to premultiply.)
    for ch in R G B A; do
        oiiotool --iconfig oiio:UnassociatedAlpha 1 nb.tif --ch "V=$ch" -o "$ch.tif"
    done
    assertTrue "X in R, G and B alike" "idiff -q -fail 0 R.tif G.tif && idiff -q -fail 0 R.tif B.tif"
    oiiotool --iconfig oiio:UnassociatedAlpha 1 nb.tif --ch X=R,Y=A -o xy.tif
    oiiotool n.png --ch X=R,Y=G -o src.tif
    db=$(oiiotool xy.tif src.tif --diff 2>&1 | sed -n 's/^ *Peak SNR = *//p')
    assertTrue "X and Y: $db dB, at least 40" "awk -v d=$db 'BEGIN { exit !(d >= 40) }'"
    run "$B/mkmip" photo.png --gpu-format uastc --threads 1 -o t1.ktx2
    run "$B/mkmip" photo.png --gpu-format uastc --threads 2 -o t2.ktx2
    assertTrue "the same bytes for any --threads" "cmp -s t1.ktx2 t2.ktx2"
    # A block of the reserved mode code: a clean exit 1 that says where.
    size=$(wc -c <t1.ktx2)
    cp t1.ktx2 bad.ktx2
    printf '\105' | dd of=bad.ktx2 bs=1 seek=$((size - 16)) conv=notrunc 2>/dev/null
    snapshot
    run "$B/mkmip" bad.ktx2 --nomipmap -o x.exr
    assert_clean_failure 1 mkmip
    assert_stderr_contains "reserved mode"
    refused_untouched mkmip "$B/mkmip" photo.png --gpu-format uastc -o x.dds
    refused_untouched mkmip "$B/mkmip" photo.png --gpu-format uastc -o x.ktx
}

test_uastc_rdo_makes_zstd_smaller_for_a_bounded_error() {
    # --rdo (UASTC rate-distortion for zstd): on a texture with smooth
    # runs (a gradient, a checker, a code value of grain), each larger
    # lambda gives a smaller zstd file and lower PSNR, the default within
    # a bounded loss (22% smaller at 2.7 dB less when written); the blocks
    # stay UASTC that Basis Universal's transcoder (three.js's) reads as
    # texkit does, every level; the same bytes for any --threads; --rdo
    # for another format, or out of range, is a usage error.
    oiiotool --pattern fill:topleft=0.1,0.5,0.9:topright=0.9,0.2,0.1:bottomleft=0.2,0.9,0.3:bottomright=0.6,0.1,0.7 256x128 3 \
        --pattern noise:type=gaussian:mean=0:stddev=0.004 256x128 3 --add \
        --pattern checker:width=16:height=16:color1=0,0,0:color2=0.2,0.2,0.2 256x128 3 --add \
        -d uint8 -o smooth.png
    last_size='' last_db=''
    for rdo in "" --rdo=0.5 --rdo --rdo=4; do
        # shellcheck disable=SC2086
        run "$B/mkmip" smooth.png --gpu-format uastc-srgb --zstd $rdo -o r.ktx2
        assert_rc 0 "mkmip --gpu-format uastc-srgb --zstd $rdo"
        "$B/mkmip" r.ktx2 --nomipmap -d uint8 -o r.tif || fail "texkit cannot read it ($rdo)"
        size=$(wc -c <r.ktx2) db=$(psnr_of smooth.png r.tif)
        if [ -n "$last_size" ]; then
            assertTrue "$rdo: $size bytes, smaller than $last_size" "[ $size -lt $last_size ]"
            assertTrue "$rdo: $db dB, under $last_db" "awk -v a=$db -v b=$last_db 'BEGIN { exit !(a < b) }'"
        else
            plain_size=$size plain_db=$db
        fi
        last_size=$size last_db=$db
        if [ "$rdo" = --rdo ]; then
            assertTrue "--rdo: $size bytes, at least 15% under $plain_size" "[ $((size * 100)) -le $((plain_size * 85)) ]"
            assertTrue "--rdo: $db dB, at most 3.5 under $plain_db" \
                "awk -v a=$db -v b=$plain_db 'BEGIN { exit !(a >= b - 3.5) }'"
            out=$(node "$NODE_DIR/uastc-transcode.mjs" r.ktx2 rt 2>&1)
            assertEquals "$out" "levels 9 256x128 opaque" "$out"
            "$B/mkmip" rt-rgba32.ktx2 --nomipmap -d uint8 -o rt.tif
            same_texels r.tif rt.tif
            assertTrue "RGBA32 is texkit's decode: $(cat "$CAP/diff")" $?
        fi
    done
    run "$B/mkmip" smooth.png --gpu-format uastc --zstd --rdo=2 --threads 1 -o t1.ktx2
    run "$B/mkmip" smooth.png --gpu-format uastc --zstd --rdo=2 --threads 2 -o t2.ktx2
    assertTrue "the same bytes for any --threads" "cmp -s t1.ktx2 t2.ktx2"
    refused_untouched mkmip "$B/mkmip" smooth.png --gpu-format bc7 --rdo -o x.ktx2
    assert_stderr_contains "--gpu-format uastc"
    refused_untouched mkmip "$B/mkmip" smooth.png --rdo -o x.ktx2
    refused_untouched mkmip "$B/mkmip" smooth.png --gpu-format uastc --rdo=0 -o x.ktx2
    refused_untouched mkmip "$B/mkmip" smooth.png --gpu-format uastc --rdo=11 -o x.ktx2
    refused_untouched mkmip "$B/mkmip" smooth.png --gpu-format uastc --rdo=x -o x.ktx2
}

test_zstd_levels_are_the_plain_levels_through_threejs() {
    # --zstd (KTX2 supercompression 2): every level, decompressed by
    # three.js's ZSTDDecoder (tests/node/ktx2-zstd.mjs), is the plain
    # file's level byte for byte; KTX2Loader loads the raw formats to the
    # same mipmaps; texkit reads it back to the same texels; the same bytes
    # for any --threads; smaller than the plain file; a damaged level is a
    # clean exit 1, --zstd on another container a usage error.
    make_color_png h.png 64 64
    make_latlong ll.exr 64
    for case in "mkmip h.png --gpu-format bc7" "mkmip h.png --gpu-format rgba16f" \
        "mkmip h.png --gpu-format astc-6x6" "latlong2cube ll.exr --size 16" \
        "diffuse-convolve ll.exr --layout cubeuv --size 16"; do
        # shellcheck disable=SC2086
        set -- $case
        tool=$1
        shift
        run "$B/$tool" "$@" -o plain.ktx2
        assert_rc 0 "$case"
        run "$B/$tool" "$@" --zstd -o z.ktx2
        assert_rc 0 "$case --zstd"
        out=$(node "$NODE_DIR/ktx2-zstd.mjs" z.ktx2 plain.ktx2 2>&1)
        assertTrue "$case: $out" "[ $? = 0 ]"
        case $* in *rgba16f* | *cubeuv*)
            assertContains "$case: KTX2Loader loads it" "$out" "KTX2Loader too" ;;
        esac
        assertTrue "$case: smaller ($(wc -c <z.ktx2) of $(wc -c <plain.ktx2) bytes)" \
            "[ $(wc -c <z.ktx2) -lt $(wc -c <plain.ktx2) ]"
        run "$B/$tool" "$@" --zstd=3 --threads 1 -o z1.ktx2
        run "$B/$tool" "$@" --zstd=3 --threads 2 -o z2.ktx2
        assertTrue "$case: the same bytes for any --threads" "cmp -s z1.ktx2 z2.ktx2"
    done
    run "$B/mkmip" h.png --gpu-format bc7 --zstd -o z.ktx2
    "$B/mkmip" z.ktx2 --nomipmap -d float -o back_z.exr
    run "$B/mkmip" h.png --gpu-format bc7 -o plain.ktx2
    "$B/mkmip" plain.ktx2 --nomipmap -d float -o back_p.exr
    assertTrue "texkit reads it back as the plain file" "idiff -q back_z.exr back_p.exr"
    # Level 0 is the last, largest blob: a byte changed near its end.
    size=$(wc -c <z.ktx2)
    cp z.ktx2 bad.ktx2
    printf '\377\377\377\377' | dd of=bad.ktx2 bs=1 seek=$((size - 8)) conv=notrunc 2>/dev/null
    snapshot
    run "$B/mkmip" bad.ktx2 -o x.exr
    assert_clean_failure 1 mkmip
    assert_stderr_contains "does not decompress"
    refused_untouched mkmip "$B/mkmip" h.png --zstd -o x.dds
    refused_untouched mkmip "$B/mkmip" h.png --zstd=23 -o x.ktx2
    refused_untouched mkmip "$B/mkmip" h.png --zstd -o x.exr
}

test_float_normals_down_a_pipe_become_unit_unorm_normals() {
    # bump2normal's float output is snorm (n); GPU formats hold n * 0.5 + 0.5.
    make_color_png h.png 64 32
    "$B/bump2normal" h.png --scale 4 -o - | "$B/mkmip" --normal-map - --gpu-format rgba8 -o n.ktx2
    for level in 0 1 3; do
        ktx2 n.ktx2 $level 0 l.bin || return
        e=$(node -e "const b = require('fs').readFileSync('l.bin'); let m = 0;
            for (let i = 0; i < b.length; i += 4) {
                const v = [0, 1, 2].map((k) => b[i + k] / 255 * 2 - 1);
                m = Math.max(m, Math.abs(Math.hypot(...v) - 1)); }
            console.log(m.toFixed(4))")
        assertTrue "level $level: | |n| - 1 | up to $e" "awk 'BEGIN { exit !($e < 0.01) }'"
    done
}

test_cube_faces_are_the_gpus_in_order_and_frame() {
    # A lat-long whose texels are their own directions, made by the test;
    # every face texel must be the direction OpenGL's table gives it, so
    # that texture(cube, d) returns the radiance from d (or, for three.js,
    # from (-x, y, z), which its flipEnvMap asks for).
    node "$NODE_DIR/cube-directions.mjs" latlong dir.pfm 256
    for conv in gl openexr threejs; do
        run "$B/latlong2cube" dir.pfm --colorspace linear --convention "$conv" --size 16 \
            --gpu-format rgba32f -o "c_$conv.ktx2"
        assert_rc 0 "latlong2cube --convention $conv"
        ktx2 "c_$conv.ktx2" || return
        frame=gl
        [ "$conv" = threejs ] && frame=threejs
        ktx2_is texkit:convention $frame
        for f in 0 1 2 3 4 5; do
            ktx2 "c_$conv.ktx2" 0 $f face.bin || return
            e=$(node "$NODE_DIR/cube-directions.mjs" check face.bin $f 16 $frame)
            # A swapped, flipped or mirrored face is off by about 1.
            assertTrue "$conv face $f: largest error $e" "awk 'BEGIN { exit !($e < 0.02) }'"
        done
    done
    # three.js's own lookup is what the threejs frame is for.
    grep -q 'textureCube( envMap, vec3( flipEnvMap \* reflectVec.x, reflectVec.yz ) )' \
        "$NODE_DIR/node_modules/three/src/renderers/shaders/ShaderChunk/envmap_fragment.glsl.js"
    assertTrue "three.js looks cubes up at (flipEnvMap x, y, z)" $?
    grep -q 'flipEnvMap.value = ( envMap.isCubeTexture && envMap.isRenderTargetTexture === false ) ? - 1 : 1' \
        "$NODE_DIR/node_modules/three/src/renderers/webgl/WebGLMaterials.js"
    assertTrue "three.js sets flipEnvMap -1 for a loaded cube texture" $?
    # A DDS cube reads back (OpenImageIO gives a gl vstrip; texkit takes
    # its frame from the file): the lat-long's own directions again.
    run "$B/latlong2cube" dir.pfm --colorspace linear --size 32 --gpu-format rgba8 -o c8.dds
    run "$B/cube2latlong" c8.dds --colorspace linear --width 128 -o back.exr
    assert_rc 0 "cube2latlong of a DDS cube"
    oiiotool -i:ch=R,G,B dir.pfm --iscolorspace linear --resize 128x64 -o ref.exr
    e=$(oiiotool back.exr --ch R,G,B ref.exr --diff 2>&1 | sed -n 's/^ *Mean error = *//p')
    assertTrue "DDS cube back to a lat-long: mean error $e" "awk 'BEGIN { exit !($e < 0.005) }'"
    # DDS: the same faces, each after the one before.
    run "$B/latlong2cube" dir.pfm --colorspace linear --convention gl --size 16 \
        --gpu-format rgba32f -o c.dds
    ktx2 c_gl.ktx2 0 3 face3.bin || return
    tail -c +$((149 + 3 * 4096)) c.dds | head -c 4096 >dds3.bin
    assertTrue "DDS face -Y equals KTX2's" "cmp -s face3.bin dds3.bin"
}

test_astc_equals_the_astcenc_command() {
    have astcenc || fail "astcenc missing: run scripts/install-deps.sh"
    oiiotool --pattern noise:type=uniform:min=0:max=1 40x24 3 -d uint8 --addc 0 -o in.png
    for size in 4x4 6x6 12x12; do
        run "$B/mkmip" in.png --gpu-format "astc-$size-srgb" --quality normal -o a.ktx2
        assert_rc 0 "astc-$size-srgb"
        ktx2 a.ktx2 0 0 mine.bin || return
        astcenc -cs in.png ref.astc "$size" -medium -silent >/dev/null
        tail -c +17 ref.astc >ref.bin # after the 16-byte .astc header
        assertTrue "astc $size: same blocks as astcenc -cs -medium" "cmp -s mine.bin ref.bin"
    done
    # ASTC HDR, which neither Mesa driver decodes: astcenc -dh decodes the
    # blocks (given an .astc header) to what texkit's reader does, and
    # near the source.
    oiiotool --pattern fill:topleft=0.1,0.5,4:topright=8,0.2,0.05:bottomleft=0.02,2,1:bottomright=30,30,30 \
        40x24 3 -d half -o h.exr
    run "$B/mkmip" h.exr --gpu-format astc-4x4-hdr --nomipmap -o h.ktx2
    assert_rc 0 "astc-4x4-hdr"
    ktx2 h.ktx2 0 0 blocks.bin || return
    # magic, block 4x4x1, size 40x24x1 (24-bit little-endian each)
    printf '\023\253\241\134\004\004\001\050\000\000\030\000\000\001\000\000' >h.astc
    cat blocks.bin >>h.astc
    astcenc -dh h.astc ref.exr -silent >/dev/null
    "$B/mkmip" h.ktx2 --nomipmap -d float -o dec.exr
    oiiotool ref.exr --ch R,G,B -o ref3.exr
    oiiotool dec.exr --ch R,G,B -o dec3.exr
    assertTrue "astc-4x4-hdr: texkit decodes what astcenc -dh does" \
        "idiff -q -fail 0 ref3.exr dec3.exr"
    e=$(idiff h.exr dec3.exr | sed -n 's/^ *Mean error = *//p')
    # (the map's mean is 8.8: measured 0.082, under 1%; PSNR 47.6 dB)
    assertTrue "astc-4x4-hdr near the source: mean error ${e:-0}" \
        "awk 'BEGIN { exit !(${e:-0} < 0.15) }'"
}

test_what_a_container_or_format_cannot_hold_is_a_usage_error() {
    make_color_png in.png 16 16
    make_color_exr h.exr 16 16
    refused_untouched mkmip "$B/mkmip" in.png --gpu-format astc-6x6 -o a.dds
    assert_stderr_contains "DDS cannot hold astc-6x6"
    refused_untouched mkmip "$B/mkmip" in.png --gpu-format bc9 -o a.ktx2
    assert_stderr_contains "bc1 bc1-srgb"
    refused_untouched mkmip "$B/mkmip" in.png --gpu-format bc1 -o a.exr
    assert_stderr_contains "--gpu-format is for .ktx2 and .dds"
    refused_untouched bump2normal "$B/bump2normal" h.exr --gpu-format rgba16f -o n.ktx2
    assert_stderr_contains "cannot hold a normal map"
    refused_untouched bump2normal "$B/bump2normal" h.exr --slopes -o s.ktx2
    refused_untouched mkmip "$B/mkmip" h.exr --normal-map --gpu-format bc1-srgb -o n.ktx2
    refused_untouched mksat "$B/mksat" in.png -o s.ktx2
    refused_untouched mkmip "$B/mkmip" in.png --layout williams -o w.ktx2
    refused_untouched mkmip "$B/mkmip" in.png --quality great -o w.ktx2
}

# One BC6H rule in every tool, over every face: signed only for negatives
# past 1/256 of the largest value (an HDRI's -0.004 of ringing was signed
# in mkmip, unsigned in latlong2cube, by whichever face came first).
test_bc6h_signed_only_for_negatives_that_matter() {
    oiiotool --pattern fill:top=4,3,2:bottom=0.2,0.1,0.05 64x32 3 -d float -o sky.exr
    oiiotool --pattern constant:color=-0.004,-0.002,-0.003 8x4 3 sky.exr --paste +40+14 -o tiny.exr
    oiiotool --pattern constant:color=-0.5,-0.5,-0.5 8x4 3 sky.exr --paste +40+14 -o neg.exr
    for tool in mkmip latlong2cube; do
        run "$B/$tool" tiny.exr -o t.ktx2 -v
        assert_rc 0 "$tool tiny negatives"
        assert_stderr_contains "KTX2 bc6h,"
        run "$B/$tool" neg.exr -o n.ktx2 -v
        assert_stderr_contains "KTX2 bc6h-signed,"
    done
}

test_premultiplied_exr_to_ktx2_says_so_unless_unpremult() {
    oiiotool --pattern fill:left=0,0,0,0:right=0.3,0.3,0.3,1 64x64 4 -d float -o p.exr
    run "$B/mkmip" p.exr -o p.ktx2 --gpu-format rgba16f
    ktx2 p.ktx2 || return
    ktx2_is flags 1
    run "$B/mkmip" p.exr --unpremult -o s.ktx2 --gpu-format rgba16f
    ktx2 s.ktx2 || return
    ktx2_is flags 0
}

test_grey_colour_in_one_channel_says_rrr1() {
    oiiotool --pattern noise:mono=1 64x64 3 -d uint8 -o grey.png
    run "$B/mkmip" grey.png --monochrome-detect -o g.ktx2
    ktx2 g.ktx2 || return
    ktx2_is KTXswizzle rrr1
    oiiotool --pattern noise 64x64 1 -d uint8 -o rough.png
    run "$B/mkmip" rough.png -o r.ktx2
    ktx2 r.ktx2 || return
    ktx2_is KTXswizzle ""
}

# gl_sample ARGS...: tests/gl/gl_sample.cpp on Mesa's driver; 77 when
# the driver (or the format's extension) is not there, said on stderr.
gl_sample() {
    if [ -z "${TEXKIT_GL_SAMPLE:-}" ]; then
        fail "no EGL/GLES 3 to build tests/gl/gl_sample.cpp: run scripts/install-deps.sh"
        return 1
    fi
    "$TEXKIT_GL_SAMPLE" "$@" 2>"$CAP/gl"
    rc=$?
    if [ $rc = 77 ]; then
        echo "gpu.sh: SKIPPED on the driver ($*): $(cat "$CAP/gl")" >&2
        return 77
    fi
    [ $rc = 0 ] || { fail "gl_sample $*: $(cat "$CAP/gl")"; return 1; }
}

# cube_sample VKFORMAT N KTX2|DDS: the driver's textureLod(cube, d) at the
# directions in dirs.bin, into out.bin.
cube_sample() {
    case $3 in
    *.ktx2)
        for f in 0 1 2 3 4 5; do ktx2 "$3" 0 $f "f$f.bin" || return 1; done ;;
    *.dds) # DX10 header (148 bytes), then each face's level 0 (one level)
        size=$(( ($(wc -c <"$3") - 148) / 6 ))
        for f in 0 1 2 3 4 5; do
            tail -c +$((149 + f * size)) "$3" | head -c "$size" >"f$f.bin"
        done ;;
    esac
    gl_sample cube "$1" "$2" f0.bin f1.bin f2.bin f3.bin f4.bin f5.bin dirs.bin out.bin
}

test_cubes_sampled_by_a_real_driver_return_their_frames_directions() {
    # Mesa's llvmpipe samples each cube at 2000 directions d; what it
    # returns must be the direction lat-long's value at d (gl: texkit's
    # frame, right-handed +Y up) or at (-x, y, z) (threejs). Mirrored
    # would be off by about 1; 64^2 faces sampled nearest are within 0.01,
    # BC6H within 0.04.
    node "$NODE_DIR/cube-directions.mjs" latlong dir.pfm 512
    node "$NODE_DIR/cube-directions.mjs" dirs dirs.bin 2000
    for case in "gl rgba32f ktx2 0.01 109" "gl rgba16f ktx2 0.01 97" "gl bc6h ktx2 0.04 143" \
        "gl rgba32f dds 0.01 109" "threejs rgba32f ktx2 0.01 109" "threejs bc6h dds 0.04 143"; do
        set -- $case
        run "$B/latlong2cube" dir.pfm --colorspace linear --convention "$1" --size 64 \
            --gpu-format "$2" -o "c.$3"
        assert_rc 0 "latlong2cube $case"
        cube_sample "$5" 64 "c.$3"
        rc=$?
        [ $rc = 77 ] && return
        [ $rc = 0 ] || continue
        e=$(node "$NODE_DIR/cube-directions.mjs" compare out.bin dirs.bin "$1")
        assertTrue "$case: the driver's lookups off by up to $e" \
            "awk 'BEGIN { exit !($e < $4) }'"
    done
    # The GGX chain's level 0 (the radiance) in both frames.
    for conv in gl threejs; do
        run "$B/diffuse-convolve" dir.pfm --colorspace linear --mips --layout vstrip --size 64 \
            --convention $conv --gpu-format rgba32f -o g.ktx2
        assert_rc 0 "diffuse-convolve --mips $conv"
        cube_sample 109 64 g.ktx2 || continue
        e=$(node "$NODE_DIR/cube-directions.mjs" compare out.bin dirs.bin $conv)
        assertTrue "GGX chain $conv, level 0: off by up to $e" "awk 'BEGIN { exit !($e < 0.01) }'"
    done
}

test_gltf_light_is_the_sky_where_babylon_samples_it() {
    # A bundle's ibl.gltf, read by Babylon.js's glTF loader (tests/node/
    # babylon-cube.mjs: its upload of each image to its face, its scene
    # conversion, its shader's cubic lookup and defines), level 0 sampled
    # by Mesa's llvmpipe where a mirror at the origin reflects each of 2000
    # glTF directions d: the sky's value at d in Babylon.js's default
    # (left-handed) scene, as the coefficients are; mirrored (the gl cube)
    # it would be off by about 1. RGBD's 8 bits on 32^2 faces: within 0.03.
    node "$NODE_DIR/cube-directions.mjs" latlong dir.pfm 256
    node "$NODE_DIR/cube-directions.mjs" dirs dirs.bin 2000
    run "$B/diffuse-convolve" dir.pfm --colorspace linear --bundle b --size 32 --min-size 4
    assert_rc 0 "--bundle"
    for hand in left right; do
        node "$NODE_DIR/babylon-cube.mjs" b/ibl.gltf dirs.bin $hand "$hand-handed" \
            >"$CAP/js" 2>&1 || { fail "Babylon.js: $(cat "$CAP/js")"; return; }
        (cd $hand && gl_sample cube 109 32 f0.bin f1.bin f2.bin f3.bin f4.bin f5.bin look.bin o.bin)
        rc=$?
        [ $rc = 77 ] && return
        [ $rc = 0 ] || return
    done
    e=$(node "$NODE_DIR/cube-directions.mjs" compare left/o.bin dirs.bin)
    assertTrue "Babylon.js, left-handed: off by up to $e" "awk 'BEGIN { exit !($e < 0.03) }'"
    # A right-handed Babylon.js scene keeps glTF's axes and negates z of
    # every cube lookup (REFLECTIONMAP_OPPOSITEZ): the light comes out half
    # a turn about +Y from the left-handed scene's (Babylon.js's own
    # difference, SH and cube alike; see diffuse-convolve(1), BUGS).
    e=$(node "$NODE_DIR/cube-directions.mjs" compare right/o.bin dirs.bin turned)
    assertTrue "Babylon.js, right-handed, half a turn: off by up to $e" \
        "awk 'BEGIN { exit !($e < 0.03) }'"
}

test_every_2d_format_decodes_on_a_real_driver_as_texkit_claims() {
    # Each format's every level, uploaded to Mesa's llvmpipe and read back
    # texel by texel, from the KTX2 and (every format but ASTC) the DDS,
    # which must decode alike: level 0 is texkit's own decoding of the file (to
    # 1.15/255: BC1's and BC4's interpolations round differently between
    # decoders; sRGB decoded by the driver), and every level is the
    # source's box-filtered level to the format's own error.
    oiiotool --pattern fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1 \
        64x32 3 --pattern noise:type=uniform:min=0:max=0.1 64x32 3 --add -d uint8 -o in.png
    "$B/mkmip" in.png --data --levels 'src#.exr' -d float -o src.exr
    "$B/mkmip" in.png --linear --levels 'srcs#.exr' -d float -o srcs.exr
    for case in "rgba8 0.004" "rgba8-srgb 0.004" "rg8 0.004" "r8 0.004" "rgba16f 0.004" \
        "rgba32f 0.004" "r11g11b10f 0.02" "rgb9e5 0.01" "bc1 0.08" "bc1-srgb 0.08" \
        "bc3 0.08" "bc3-srgb 0.08" "bc4 0.03" "bc5 0.03" "bc7 0.03" "bc7-srgb 0.03" \
        "bc6h 0.03" "astc-4x4 0.03" "astc-6x6-srgb 0.06" "astc-8x8 0.08"; do
        set -- $case
        srgb=
        case $1 in *srgb) srgb=s ;; esac
        data=--data
        [ -n "$srgb" ] && data=
        # shellcheck disable=SC2086
        run "$B/mkmip" in.png $data --gpu-format "$1" -o t.ktx2
        assert_rc 0 "mkmip --gpu-format $1"
        ktx2 t.ktx2 || return
        vk=$(sed -n 's/^vkFormat //p' "$CAP/ktx2")
        n=$(sed -n 's/^levels //p' "$CAP/ktx2")
        files=""
        l=0
        while [ $l -lt "$n" ]; do
            ktx2 t.ktx2 $l 0 "l$l.bin" || return
            files="$files l$l.bin"
            l=$((l + 1))
        done
        # shellcheck disable=SC2086
        gl_sample 2d "$vk" 64 32 "$n" $files got
        rc=$?
        [ $rc = 77 ] && continue
        [ $rc = 0 ] || continue
        # The same texture as DDS (every format DDS holds): its levels to the
        # driver, which must return what it returned for the KTX2.
        case $1 in
        astc*) ;;
        *)
            # shellcheck disable=SC2086
            run "$B/mkmip" in.png $data --gpu-format "$1" -o t.dds
            assert_rc 0 "mkmip --gpu-format $1 -o t.dds"
            at=128
            [ "$(head -c 88 t.dds | tail -c 4)" = DX10 ] && at=148
            dds_files=""
            l=0
            for size in $(sed -n 's/^levelBytes //p' "$CAP/ktx2" | tr , ' '); do
                tail -c +$((at + 1)) t.dds | head -c "$size" >"d$l.bin"
                dds_files="$dds_files d$l.bin"
                at=$((at + size))
                l=$((l + 1))
            done
            assertEquals "$1: the DDS holds its levels and nothing else" "$at" "$(wc -c <t.dds)"
            # shellcheck disable=SC2086
            gl_sample 2d "$vk" 64 32 "$n" $dds_files gotd || continue
            l=0
            while [ $l -lt "$n" ]; do
                assertTrue "$1 level $l: the driver decodes the DDS as the KTX2" \
                    "cmp -s gotd$l.bin got$l.bin"
                l=$((l + 1))
            done
            ;;
        esac
        # The channels the format holds, the rest as the driver fills them.
        ch="R,G,B"
        case $1 in r8|bc4) ch="0,G=0.0,B=0.0" ;; rg8|bc5) ch="0,1,B=0.0" ;; esac
        "$B/mkmip" t.ktx2 --nomipmap --linear -d float -o dec.exr
        oiiotool dec.exr --ch "$ch" --chnames R,G,B -o dec3.exr
        node "$NODE_DIR/cube-directions.mjs" pfm got0.bin 64 32 got0.pfm
        # In linear light one sRGB code near white is 2.3 linear codes.
        tol=0.0045
        [ -n "$srgb" ] && tol=0.0105
        assertTrue "$1 level 0: the driver decodes what texkit does ($(idiff got0.pfm dec3.exr | grep -i 'max error'))" \
            "idiff -q -fail $tol -warn $tol got0.pfm dec3.exr"
        l=0
        while [ $l -lt "$n" ]; do
            w=$((64 >> l)); h=$((32 >> l)); [ $h -lt 1 ] && h=1
            node "$NODE_DIR/cube-directions.mjs" pfm "got$l.bin" $w $h "got$l.pfm"
            oiiotool "src$srgb$l.exr" --ch "$ch" --chnames R,G,B -o ref.exr
            e=$(idiff got$l.pfm ref.exr | sed -n 's/^ *Mean error = *//p')
            e=${e:-0} # idiff prints no errors for equal images
            assertTrue "$1 level $l ($w x $h): mean error $e against the source's level" \
                "awk 'BEGIN { exit !($e < $2) }'"
            l=$((l + 1))
        done
    done
}

test_cube_faces_are_cmgens() {
    # Filament's cmgen mirrors its faces by default: the gl frame; with
    # --no-mirror, three.js's.
    have cmgen || { fail "cmgen missing: run scripts/install-deps.sh"; return; }
    node "$NODE_DIR/cube-directions.mjs" latlong dir.pfm 256
    oiiotool dir.pfm -d float -o dir.exr
    cmgen --format=exr --size=32 --extract=m dir.exr >/dev/null 2>&1
    cmgen --format=exr --size=32 --no-mirror --extract=n dir.exr >/dev/null 2>&1
    "$B/latlong2cube" dir.exr --size 32 --convention gl --layout faces --face-names px -o 'g_%.exr'
    "$B/latlong2cube" dir.exr --size 32 --convention threejs --layout faces --face-names px \
        -o 't_%.exr'
    for f in px nx py ny pz nz; do
        assertTrue "gl $f is cmgen's" "idiff -q -fail 0.02 -warn 0.02 m/dir/$f.exr g_$f.exr"
        assertTrue "threejs $f is cmgen --no-mirror's" \
            "idiff -q -fail 0.02 -warn 0.02 n/dir/$f.exr t_$f.exr"
        assertFalse "gl $f is not cmgen --no-mirror's" \
            "idiff -q -fail 0.02 -warn 0.02 n/dir/$f.exr g_$f.exr"
    done
}

test_threejs_atlas_is_texkits_ggx_through_threejs_loader_and_shader() {
    # diffuse-convolve --layout cubeuv, loaded by three.js's KTX2Loader (in
    # node) and looked up by three.js's own textureCubeUV (its shader chunk
    # and CUBEUV_* defines, from npm's three) on Mesa's driver, against
    # texkit's GGX lat-long at the same roughness, on the direction-
    # coloured map (smooth, so every difference is the atlas's): at r = 0
    # the map itself in texkit's frame (mirrored in x would be off by about
    # 1), at each level's roughness and between levels within 1% (a tile at
    # the wrong offset or roughness is off by 3-10%), r = 1 (three.js's
    # irradiance lookup, times pi) E/pi.
    node "$NODE_DIR/cube-directions.mjs" latlong dir.pfm 256
    run "$B/diffuse-convolve" dir.pfm --colorspace linear --layout cubeuv --size 64 -o pm.ktx2
    assert_rc 0 "--layout cubeuv"
    ktx2 pm.ktx2 || return
    ktx2_is vkFormat 97
    ktx2_is width 336
    ktx2_is height 256
    mkdir -p js
    node "$NODE_DIR/threejs-cubeuv.mjs" load pm.ktx2 js >size 2>"$CAP/js" \
        || { fail "three.js's KTX2Loader: $(cat "$CAP/js")"; return; }
    assertEquals "the size three.js reads" "336 256" "$(cat size)"
    for r in 0 0.06 0.1078 0.13 0.1524 0.18 0.21 0.25 0.305 0.35 0.4 0.5333 0.6 0.8 0.9 1; do
        node "$NODE_DIR/threejs-cubeuv.mjs" queries 64 32 $r q.bin
        gl_sample cubeuv 336 256 js/atlas.bin js/cubeuv.glsl q.bin out.bin
        rc=$?
        [ $rc = 77 ] && return
        [ $rc = 0 ] || return
        if [ $r = 0 ]; then
            run "$B/cube2latlong" dir.pfm --colorspace linear --width 64 --gpu-format rgba32f \
                -o ref.ktx2
        else
            run "$B/diffuse-convolve" dir.pfm --colorspace linear --ggx $r --width 64 \
                --tolerance 1e-3 --gpu-format rgba32f -o ref.ktx2
        fi
        assert_rc 0 "the reference at roughness $r"
        set -- $(node "$NODE_DIR/threejs-cubeuv.mjs" compare out.bin ref.ktx2)
        assertTrue "roughness $r: three.js's lookup off by up to $4 (RMS $1)" \
            "awk 'BEGIN { exit !($4 < 0.01) }'"
    done
    # The atlas's own texels on a sky with a bright patch (sharp, so a tile
    # at the wrong roughness is off by far more than 1%): three.js's lookup
    # at each tile's texel centres and the roughness the file claims for
    # it is that texel alone, which must be texkit's GGX there (diffuse-
    # convolve --shade with the directions as normals and views).
    oiiotool --pattern constant:color=40,24,8 4x4 3 --pattern constant:color=0.1,0.2,0.3 128x64 3 \
        --paste +40+20 -d float -o sky.exr
    run "$B/diffuse-convolve" sky.exr --layout cubeuv --size 64 -o sky.ktx2
    assert_rc 0 "--layout cubeuv of the sky"
    node "$NODE_DIR/threejs-cubeuv.mjs" load sky.ktx2 js >size 2>"$CAP/js" \
        || { fail "three.js's KTX2Loader: $(cat "$CAP/js")"; return; }
    for m in 5 4 3 2 1 0 -1 -2; do
        r=$(node "$NODE_DIR/threejs-cubeuv.mjs" centres sky.ktx2 $m q.bin n.pfm)
        gl_sample cubeuv 336 256 js/atlas.bin js/cubeuv.glsl q.bin out.bin || return
        run "$B/diffuse-convolve" sky.exr --shade n.pfm --view n.pfm --kd 0 --ks 1 --ggx "$r" \
            --tolerance 1e-3 --gpu-format rgba32f -o ref.ktx2
        assert_rc 0 "GGX at roughness $r"
        set -- $(node "$NODE_DIR/threejs-cubeuv.mjs" compare out.bin ref.ktx2)
        assertTrue "mip $m (roughness $r): three.js reads its texels off by up to $4" \
            "awk 'BEGIN { exit !($4 < 0.01) }'"
    done
    refused_untouched diffuse-convolve "$B/diffuse-convolve" dir.pfm --layout cubeuv --size 48 -o x.ktx2
    refused_untouched diffuse-convolve "$B/diffuse-convolve" dir.pfm --layout cubeuv --min-size 4 -o x.ktx2
    refused_untouched diffuse-convolve "$B/diffuse-convolve" dir.pfm --layout cubeuv -o x.png
}

run_shunit2
