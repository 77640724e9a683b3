#!/bin/sh
# mkmip's own behaviour: level sizes, equality with maketx, layouts, level
# files, pipes, normal maps, colour, bad input.
. "$(dirname "$0")/lib.sh"
T="$TEXKIT_BIN/mkmip"

mip_levels() { iinfo -v "$1" | sed -n 's/^ *MIP-map levels: //p'; }

# A run whose stream output fails (/dev/full) leaves the level files that
# were there before as they were: all or nothing.
test_failed_stream_keeps_existing_level_files() {
    make_color_png c.png 64 64
    for i in 0 1 2 3 4 5 6; do echo "old $i" >"l$i.png"; done
    sums=$(cksum l*.png)
    run "$T" c.png -o /dev/full --levels 'l#.png'
    assert_rc 1 mkmip
    assertEquals "old level files kept" "$sums" "$(cksum l*.png)"
}

# GPU outputs keep the documented bound (7 x --max-memory + 64 MiB) too:
# the encoded levels are written in place one by one, never held as a
# chain or copied into a whole file. A one-channel 2048^2 float map into
# rgba32f (four times the texels' bytes) under a 16M budget.
test_gpu_output_peak_memory_within_the_bound() {
    [ -x /usr/bin/time ] || fail "/usr/bin/time missing: run scripts/install-deps.sh"
    if grep -q __asan_init "$T"; then
        startSkipping
        return 0
    fi
    oiiotool --pattern noise 2048x2048 1 -d float -o g1.exr
    for e in ktx2 dds; do
        /usr/bin/time -f %M -o peak "$T" g1.exr -o "g1.$e" --gpu-format rgba32f \
            --max-memory 16M 2>err
        assertEquals "g1.$e: $(cat err)" 0 $?
        peak=$(tail -n 1 peak)
        assertTrue "$e: peak ${peak} KiB within 7 x 16 MiB + 64 MiB" \
            "[ $peak -le $(((7 * 16 + 64) * 1024)) ]"
    done
}

test_level_sizes_floor_to_1x1() {
    make_color_exr in.exr 1000 1000
    run "$T" in.exr -o out.exr
    assert_rc 0 "mkmip"
    assertEquals "1000x1000 500x500 250x250 125x125 62x62 31x31 15x15 7x7 3x3 1x1" \
        "$(mip_levels out.exr)"
    make_color_png rect.png 64 16
    run "$T" rect.png -o rect.tx
    assert_rc 0 "mkmip rect"
    assertEquals "64x16 32x8 16x4 8x2 4x1 2x1 1x1" "$(mip_levels rect.tx)"
}

test_tiled_zip_texture_metadata() {
    make_color_exr in.exr 100 100
    run "$T" in.exr -o out.exr --wrap periodic --tile 32 16
    assert_rc 0 "mkmip"
    info=$(iinfo -v out.exr)
    echo "$info" | grep -q 'tile size: 32 x 16' || fail "tile size: $info"
    echo "$info" | grep -q 'compression: "zip"' || fail "zip compression"
    echo "$info" | grep -q 'textureformat: "Plain Texture"' || fail "textureformat"
    echo "$info" | grep -q 'wrapmodes: "periodic,periodic"' || fail "wrapmodes"
    echo "$info" | grep -q 'oiio:AverageColor' || fail "average colour"
    echo "$info" | grep -q 'DateTime' && fail "no wall-clock stamp"
    run "$T" in.exr -o out.tx --swrap mirror --twrap black
    iinfo -v out.tx | grep -q 'wrapmodes: "mirror,black"' || fail "per-axis wrap"
}

test_default_zip_stores_only_what_does_not_pay_uncompressed() {
    # ZIP at the default level samples every group of 64 tiles: grain-like
    # float noise (ZIP saves about 2% there) is stored as it is, smooth
    # texels compressed as by an explicit level; the texels are the same.
    oiiotool --pattern noise:type=uniform:min=0.5:max=1:seed=5 512x512 3 -d float -o grain.exr
    oiiotool --pattern fill:topleft=0.1,0.2,0.3:topright=0.9,0.5,0.1:bottomleft=0.3,0.8,0.2:bottomright=1,1,1 \
        512x512 3 -d float -o smooth.exr
    for f in grain smooth; do
        run "$T" $f.exr -o $f-default.exr
        assert_rc 0 "mkmip $f"
        run "$T" $f.exr --compression zip:4 -o $f-zip4.exr
        assert_rc 0 "mkmip $f zip:4"
        run idiff -a $f-default.exr $f-zip4.exr
        assert_rc 0 "$f: the same texels"
    done
    set -- $(wc -c <grain-default.exr) $(wc -c <grain-zip4.exr)
    assertTrue "grain: some tiles stored as they are ($1 against $2 bytes)" "[ $1 -gt $(($2 + 4096)) ]"
    assertTrue "grain: by less than 3% ($1 against $2 bytes)" "[ $1 -lt $(($2 * 103 / 100)) ]"
    set -- $(wc -c <smooth-default.exr) $(wc -c <smooth-zip4.exr)
    assertTrue "smooth: as zip:4 ($2 bytes) but the command line: $1" \
        "[ $1 -le $2 ] && [ $1 -gt $(($2 - 64)) ]"
}

test_tx_holds_what_maketx_writes_without_openimageio() {
    # texkit writes tiled TIFF itself (lib/io/src/tiff_io.h): OIIO reads
    # its .tx with the attributes maketx's has (every iinfo line but the
    # stamps, the average's digits and the alpha's association), and with
    # the texels OIIO's own writer stores for the same levels (reached
    # through --compression lzw, which texkit leaves to OIIO), RGB, RGBA
    # and float alike; the same bytes at any --threads; without loading
    # OIIO's module (strace: no libOpenImageIO). Straight colour is marked
    # unassociated (OIIO's writer said associated), so OIIO premultiplies
    # it on read, as maketx stores it.
    have maketx || startSkipping
    oiiotool --pattern fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1 \
        128x64 3 -d uint8 -o rgb.png
    oiiotool --pattern fill:topleft=0.9,0.1,0.2,1:topright=0.1,0.8,0.3,0.5:bottomleft=0.2,0.3,0.9,0.2:bottomright=0.8,0.7,0.1,0 \
        64x64 4 -d uint8 -o rgba.png
    oiiotool --pattern noise:type=uniform:min=0:max=4 64x32 4 -d float -o f.exr
    for input in rgb.png rgba.png f.exr; do
        run "$T" $input --wrap black -o tk.tx
        assert_rc 0 "mkmip $input"
        maketx $input -o mk.tx >/dev/null 2>&1
        for f in tk mk; do
            iinfo -v -a $f.tx | sed 's/^[a-z]*\.tx/X/' |
                grep -vE 'Software|DateTime|fovcot|oiio:SHA-1|oiio:AverageColor|UnassociatedAlpha' >$f.info
        done
        assertEquals "$input: as OIIO reads maketx's" "$(cat mk.info)" "$(cat tk.info)"
        run "$T" $input --wrap black --compression lzw -o oiio.tif
        assert_rc 0 "mkmip $input, OIIO's writer"
        for f in tk.tx oiio.tif; do
            oiiotool -a --iconfig oiio:UnassociatedAlpha 1 $f -d float -o $f.exr
        done
        run idiff -a -fail 0 -warn 0 tk.tx.exr oiio.tif.exr
        assert_rc 0 "$input: the texels of OIIO's writer: $(grep -m1 Max "$CAP/out")"
        # OIIO's TextureSystem (testtex: a warped plane, every level) sees
        # maketx's file: within one 8-bit step.
        testtex tk.tx --res 96 96 -d float -o tt_tk.exr >/dev/null 2>&1
        testtex mk.tx --res 96 96 -d float -o tt_mk.exr >/dev/null 2>&1
        run idiff -fail 0.0045 tt_tk.exr tt_mk.exr
        assert_rc 0 "$input: TextureSystem lookups of maketx's: $(grep -m1 Max "$CAP/out")"
        run "$T" $input --wrap black --threads 1 -o tk1.tx
        run "$T" $input --wrap black --threads 2 -o tk2.tx
        assertTrue "$input: the same bytes on one thread as on two (but the name)" \
            "sed 's/-o tk1\.tx/-o tk2.tx/g' tk1.tx | cmp -s - tk2.tx"
    done
    "$T" rgba.png -o s.tx
    assertTrue "straight alpha says so" "iinfo -v s.tx | grep -q 'tiff:UnassociatedAlpha: 1'"
    "$T" rgba.png --premultiplied -o p.tx
    assertFalse "premultiplied is associated" "iinfo -v p.tx | grep -q UnassociatedAlpha"
    if command -v strace >/dev/null 2>&1; then
        strace -f -e trace=openat -o trace "$T" rgb.png -o s.tx
        assertFalse "no OpenImageIO loaded" "grep -q libOpenImageIO trace"
    fi
}

# reads_as_oiio FILE THROUGH_OIIO: mkmip reads FILE (as data, to NAME.exr)
# to the texels OIIO decodes (alpha as stored), loading OIIO's module only
# when THROUGH_OIIO is yes.
reads_as_oiio() {
    strace -f -e trace=openat -o trace "$T" "$1" --nomipmap -d float --data -o "${1%.*}.exr" \
        2>"$CAP/err"
    assertEquals "$1: $(cat "$CAP/err")" 0 $?
    oiiotool --iconfig oiio:UnassociatedAlpha 1 "$1" -d float -o want.exr
    run idiff -fail 0 -warn 0 want.exr "${1%.*}.exr"
    assert_rc 0 "$1: OIIO's texels: $(grep -m1 Max "$CAP/out")"
    if [ "$2" = yes ]; then
        assertTrue "$1 through OIIO" "grep -q libOpenImageIO trace"
    else
        assertFalse "$1: no OpenImageIO loaded" "grep -q libOpenImageIO trace"
    fi
}

test_jpeg_reads_as_openimageio_reads_it_without_it() {
    # texkit reads grey and colour JPEG through libjpeg itself (lib/io/src/
    # jpeg_io.h): the texels OIIO decodes, tagged sRGB, from a file or a
    # pipe, without loading OIIO's module; CMYK still goes through OIIO; a
    # damaged or cut file is a clean exit 1.
    oiiotool --pattern fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1 \
        96x64 3 --pattern noise:type=uniform:min=0:max=0.2 96x64 3 --add -d uint8 -o rgb.png
    oiiotool rgb.png -o rgb.jpg
    oiiotool rgb.png --chsum:weight=0.3,0.6,0.1 -d uint8 -o grey.jpg
    /usr/bin/convert rgb.png -colorspace CMYK cmyk.jpg
    for f in rgb grey cmyk; do
        run "$T" $f.jpg --nomipmap -d float -v -o $f.exr
        assert_rc 0 "$f.jpg"
        assert_stderr_contains "colour space sRGB"
        oiiotool $f.jpg -d float -o want.exr
        run idiff -fail 0 -warn 0 want.exr $f.exr
        assert_rc 0 "$f.jpg: OIIO's texels: $(grep -m1 Max "$CAP/out")"
    done
    cat rgb.jpg | "$T" - --nomipmap -d float -o piped.exr
    assertTrue "from a pipe" "idiff -q -fail 0 rgb.exr piped.exr"
    if command -v strace >/dev/null 2>&1; then
        strace -f -e trace=openat -o trace "$T" rgb.jpg -o s.tx
        assertFalse "no OpenImageIO loaded" "grep -q libOpenImageIO trace"
    fi
    head -c $(($(wc -c <rgb.jpg) / 2)) rgb.jpg >cut.jpg
    cp rgb.jpg bad.jpg # an end marker inside the scan's data
    printf '\377\331' | dd of=bad.jpg bs=1 seek=3000 conv=notrunc 2>/dev/null
    snapshot
    for f in cut.jpg bad.jpg; do
        run "$T" $f -o out.exr
        assert_clean_failure 1 mkmip
        assert_stderr_contains "$f: "
    done
}

test_targa_reads_as_openimageio_reads_it_without_it() {
    # texkit reads 8-bit grey, RGB and RGBA Targa itself, raw or RLE, from
    # the bottom or the top (lib/io/src/tga_io.h): the texels OIIO decodes
    # (straight alpha, as stored), without loading OIIO's module; a cut
    # file is a clean exit 1; what it leaves to OIIO (colour-mapped) reads.
    [ -x /usr/bin/convert ] || fail "ImageMagick missing: run scripts/install-deps.sh"
    oiiotool --pattern fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1 \
        96x64 3 --pattern noise:type=uniform:min=0:max=0.2 96x64 3 --add -d uint8 -o rgb.png
    oiiotool --pattern fill:topleft=0.9,0.1,0.2,1:topright=0.1,0.8,0.3,0.5:bottomleft=0.2,0.3,0.9,0.2:bottomright=0.8,0.7,0.1,0 \
        64x64 4 -d uint8 -o rgba.png
    oiiotool rgb.png -o oiio_rgb.tga
    oiiotool rgba.png -o oiio_rgba.tga
    oiiotool rgb.png --compression rle -o oiio_rle.tga
    /usr/bin/convert rgb.png im_rgb.tga
    /usr/bin/convert rgba.png im_rgba.tga
    /usr/bin/convert rgb.png -compress RLE im_rle.tga
    /usr/bin/convert rgb.png -colorspace Gray im_grey.tga
    /usr/bin/convert rgb.png -colors 16 -type Palette im_palette.tga
        for f in oiio_rgb oiio_rgba oiio_rle im_rgb im_rgba im_rle im_grey im_palette; do
        [ $f = im_palette ] && through=yes || through=no
        reads_as_oiio $f.tga $through
    done
    head -c 3000 im_rle.tga >cut_rle.tga
    head -c 3000 im_rgb.tga >cut_raw.tga
    snapshot
    for f in cut_rle.tga cut_raw.tga; do
        run "$T" $f -o out.exr
        assert_clean_failure 1 mkmip
        assert_stderr_contains "$f: not a readable Targa: the file ends early"
    done
}

test_tiff_reads_as_openimageio_reads_it_without_it() {
    # texkit reads grey and RGB TIFF (with or without one alpha, 8/16-bit or
    # half/float, strips or tiles, any compression but old JPEG) through
    # libtiff itself (lib/io/src/tiff_read.h): the texels OIIO decodes, its
    # colour tag (EXIF ColorSpace: sRGB), from a file or a pipe, without
    # loading OIIO's module; what it leaves to OIIO (palette, separate
    # planes) reads; a cut or damaged file is a clean exit 1.
    [ -x /usr/bin/convert ] || fail "ImageMagick missing: run scripts/install-deps.sh"
    oiiotool --pattern fill:topleft=0.9,0.1,0.2:topright=0.1,0.8,0.3:bottomleft=0.2,0.3,0.9:bottomright=0.8,0.7,0.1 \
        96x64 3 --pattern noise:type=uniform:min=0:max=0.2 96x64 3 --add -d uint8 -o rgb.png
    oiiotool --pattern fill:topleft=0.9,0.1,0.2,1:topright=0.1,0.8,0.3,0.5:bottomleft=0.2,0.3,0.9,0.2:bottomright=0.8,0.7,0.1,0 \
        64x64 4 -d uint8 -o rgba.png
    oiiotool rgb.png -o o_rgb8.tif
    oiiotool rgba.png -o o_rgba8.tif
    oiiotool rgb.png -d uint16 --tile 16 16 -o o_tiled16.tif
    oiiotool rgb.png -d half -o o_half.tif
    oiiotool rgb.png -d float --compression lzw -o o_float.tif
    oiiotool rgb.png --ch R -o o_grey.tif
    oiiotool rgba.png --ch R,A -o o_greya.tif
    oiiotool rgba.png --planarconfig separate -o o_planar.tif
    /usr/bin/convert rgba.png im_rgba.tif
    /usr/bin/convert rgb.png -compress LZW -endian MSB im_lzw_msb.tif
    /usr/bin/convert rgb.png -compress RLE im_packbits.tif
    /usr/bin/convert rgb.png -compress JPEG im_jpeg.tif
    /usr/bin/convert rgb.png -depth 16 -define quantum:format=floating-point im_half.tif
    /usr/bin/convert rgb.png -colors 16 -type Palette im_palette.tif
    for f in o_rgb8 o_rgba8 o_tiled16 o_half o_float o_grey o_greya o_planar \
        im_rgba im_lzw_msb im_packbits im_jpeg im_half im_palette; do
                case $f in o_planar | im_palette) through=yes ;; *) through=no ;; esac
        reads_as_oiio $f.tif $through
    done
    run "$T" o_rgb8.tif -v -o c.exr
    assert_stderr_contains "colour space sRGB (from the file)"
    run "$T" im_lzw_msb.tif -v -o c.exr
    assert_stderr_contains "colour space sRGB (taken for integer data)"
    cat o_tiled16.tif | "$T" - --nomipmap -d float --data -o piped.exr
    assertTrue "from a pipe" "idiff -q -fail 0 o_tiled16.exr piped.exr"
    # Rows of tiles are decoded on every thread: the same texels on one.
    "$T" o_tiled16.tif --threads 1 --nomipmap -d float --data -o one.exr
    assertTrue "one thread" "idiff -q -fail 0 o_tiled16.exr one.exr"
    oiiotool rgb.png -d uint16 --tile 16 16 --compression zip -o z.tif
    head -c $(($(wc -c <z.tif) / 2)) z.tif >cut.tif
    cp z.tif bad.tif # a tile's deflate stream overwritten
    head -c 2000 /dev/zero | tr '\0' 'x' | dd of=bad.tif bs=1 seek=1000 conv=notrunc 2>/dev/null
    snapshot
    for f in cut.tif bad.tif; do
        run "$T" $f -o out.exr
        assert_clean_failure 1 mkmip
        assert_stderr_contains "$f: "
    done
}

test_associated_alpha_tiff_is_premultiplied_colour() {
    # A TIFF whose alpha is associated (ExtraSamples 1, as maketx's .tx of
    # an RGBA PNG) holds premultiplied colour: it reads as such, through
    # texkit's reader and through OIIO's (separate planes), so its level 0
    # is the PNG's own within 8-bit rounding (it was premultiplied a
    # second time: 0.25 off).
    have maketx || startSkipping
    oiiotool --pattern fill:topleft=0.9,0.1,0.2,1:topright=0.1,0.8,0.3,0.5:bottomleft=0.2,0.3,0.9,0.2:bottomright=0.8,0.7,0.1,0 \
        96x64 4 -d uint8 -o rgba.png
    maketx rgba.png -o mk.tx >/dev/null 2>&1
    oiiotool mk.tx --planarconfig separate -o planar.tif
    "$T" rgba.png --nomipmap -d float -o want.exr
    for f in mk.tx planar.tif; do
        run "$T" $f --nomipmap -d float -o got.exr
        assert_rc 0 "mkmip $f"
        run idiff -fail 0.0045 want.exr got.exr
        assert_rc 0 "$f: the PNG's colour: $(grep -m1 Max "$CAP/out")"
    done
}

test_box_levels_equal_maketx_on_power_of_two() {
    have maketx || startSkipping
    make_color_exr in.exr 256 256
    maketx --filter box in.exr -o ref.exr >/dev/null 2>&1
    run "$T" in.exr -o out.exr
    assert_rc 0 "mkmip"
    assertEquals "same levels" "$(mip_levels ref.exr)" "$(mip_levels out.exr)"
    run idiff -a -fail 1e-4 -failrelative 1e-4 ref.exr out.exr
    assert_rc 0 "idiff -a against maketx: $(cat "$CAP/out")"
}

test_every_filter_keeps_a_constant_image() {
    oiiotool --pattern constant:color=0.25,0.5,0.75 37x23 3 -d float -o c.exr
    for f in box triangle lanczos3 kaiser mitchell catmull-rom; do
        run "$T" c.exr -o out.exr --filter "$f"
        assert_rc 0 "mkmip --filter $f"
        for level in 1 3 5; do
            stats=$(oiiotool out.exr --selectmip $level --printstats | sed -n 's/^ *Stats Min: *//p')
            assertEquals "$f level $level min" "0.250000 0.500000 0.750000 (float)" "$stats"
        done
    done
}

test_williams_layout_geometry() {
    oiiotool --pattern constant:color=0.2,0.4,0.6 64x64 3 -d float -o c.exr
    run "$T" c.exr -o w.exr --layout williams
    assert_rc 0 "mkmip --layout williams"
    assertEquals "w.exr :  128 x  128, 1 channel, float openexr" "$(iinfo w.exr)"
    # R plane top-left, G top-right, B bottom-left, level 1 R at (64,64).
    for probe in "10,10 0.2" "100,10 0.4" "10,100 0.6" "70,70 0.2" "100,70 0.4"; do
        set -- $probe
        v=$(oiiotool w.exr --crop 1x1+${1%,*}+${1#*,} --printstats | sed -n 's/^ *Stats Avg: *//p')
        assertEquals "value at $1" "$(printf '%.6f (float)' "$2")" "$v"
    done
    make_color_png c.png 32 32
    run "$T" c.png -o w.png --layout williams
    assert_rc 0 "williams to png"
}

test_levels_pattern_writes_one_file_per_level() {
    make_color_exr in.exr 16 8
    run "$T" in.exr -o out.exr --levels 'lvl-#.exr'
    assert_rc 0 "mkmip --levels"
    assertEquals "lvl-0.exr lvl-1.exr lvl-2.exr lvl-3.exr lvl-4.exr" \
        "$(ls lvl-*.exr | sort | tr '\n' ' ' | sed 's/ $//')"
    assertEquals "lvl-2.exr :    4 x    2, 3 channel, float openexr" "$(iinfo lvl-2.exr)"
    run idiff lvl-3.exr out.exr
    # level 3 of the texture equals the level file
    oiiotool out.exr --selectmip 3 -o sel.exr
    run idiff lvl-3.exr sel.exr
    assert_rc 0 "level file equals the texture's level"
    snapshot
    run "$T" in.exr -o out2.exr --levels 'no-hash.exr'
    assert_clean_failure 2 mkmip
}

test_stdin_and_stdout() {
    make_color_exr in.exr 64 64
    run "$T" in.exr -o ref.exr
    run_stdin in.exr "$T" - -o out.exr
    assert_rc 0 "mkmip - -o out.exr"
    run idiff -a -fail 0 ref.exr out.exr
    assert_rc 0 "stdin gives the same texture"
    run "$T" in.exr -o -
    assert_rc 0 "mkmip in.exr -o -"
    cp "$(stdout_file)" piped.exr
    assertEquals "$(mip_levels ref.exr)" "$(mip_levels piped.exr)"
    run idiff -a ref.exr piped.exr
    assert_rc 0 "stdout texture equals the file"
    make_color_png in.png 32 32
    run_stdin in.png "$T" - -o from_png.tx
    assert_rc 0 "png on stdin"
    run_stdin in.png "$T" - -o w.png --layout williams --levels 'l#.png'
    assert_rc 0 "stdin with the in-memory path"
    assertTrue "level files from stdin" "[ -s l5.png ]"
}

test_srgb_input_is_filtered_in_linear_light() {
    # A 0/255 checker averages to linear 0.5, which is sRGB code 188, not 128.
    oiiotool --pattern checker:width=1:height=1 16x16 3 -d uint8 -o chk.png
    run "$T" chk.png -o out.tx
    assert_rc 0 "mkmip"
    v=$(oiiotool out.tx --selectmip 1 -d uint8 --printstats | sed -n 's/^ *Stats Avg: *//p')
    assertEquals "sRGB of linear 0.5 (188/255)" "0.737255 0.737255 0.737255 (float)" "$v"
    run "$T" chk.png -o lin.exr --linear -d float
    v=$(oiiotool lin.exr --selectmip 1 --printstats | sed -n 's/^ *Stats Avg: *//p')
    assertEquals "linear output" "0.500000 0.500000 0.500000 (float)" "$v"
}

test_normal_map_levels_are_unit_with_variance() {
    # +-45 degree stripes: mean normal length cos(45) at level 1.
    oiiotool --pattern constant:color=-0.70710678,0,0.70710678 1x8 3 -d float -o a.exr
    oiiotool --pattern constant:color=0.70710678,0,0.70710678 1x8 3 -d float -o b.exr
    oiiotool a.exr b.exr --mosaic 2x1 -o ab.exr
    oiiotool ab.exr ab.exr ab.exr ab.exr --mosaic 4x1 -o n.exr
    run "$T" n.exr -o out.exr --normal-map --variance-alpha
    assert_rc 0 "mkmip --normal-map"
    v=$(oiiotool out.exr --selectmip 1 --printstats | sed -n 's/^ *Stats Avg: *//p')
    assertEquals "level 1 is +z with alpha 1-cos45" \
        "0.000000 0.000000 1.000000 0.292893 (float)" "$v"
    snapshot
    run "$T" n.exr -o out2.exr --variance-alpha
    assert_clean_failure 2 mkmip
}

test_bad_arguments_and_formats() {
    make_color_exr in.exr 16 16
    snapshot
    run "$T" in.exr -o out.png
    assert_clean_failure 2 mkmip
    assert_stderr_contains ".exr"
    run "$T" in.exr -o out.exr --filter gaussian
    assert_clean_failure 2 mkmip
    run "$T" in.exr -o out.exr --wrap tile
    assert_clean_failure 2 mkmip
    run "$T" in.exr -o out.exr --tile 0 64
    assert_clean_failure 2 mkmip
    run "$T" in.exr -o out.exr --layout ripmap
    assert_clean_failure 2 mkmip
}

test_same_bytes_for_any_thread_count() {
    make_color_exr in.exr 300 200
    run "$T" in.exr -o a.exr --threads 1 --filter lanczos3
    run "$T" in.exr -o b.exr --threads 2 --filter lanczos3
    mv b.exr a2.exr; mv a.exr a1.exr
    # Software records the output name: write both under one name in turn.
    run "$T" in.exr -o x.exr --threads 1 --filter lanczos3; mv x.exr t1.exr
    run "$T" in.exr -o x.exr --threads 2 --filter lanczos3; mv x.exr t2.exr
    cmp -s t1.exr t2.exr || fail "--threads 1 and 2 differ"
    # TIFF too: edge tiles of the small levels are padded, not left to chance.
    make_color_png in.png 200 120
    run "$T" in.png -o x.tx --threads 1; mv x.tx u1.tx
    run "$T" in.png -o x.tx --threads 2; mv x.tx u2.tx
    run "$T" in.png -o x.tx; mv x.tx u3.tx
    cmp -s u1.tx u2.tx || fail ".tx differs between --threads 1 and 2"
    cmp -s u1.tx u3.tx || fail ".tx differs between runs"
}

test_texture_system_reads_the_output() {
    have testtex || startSkipping
    make_color_exr in.exr 128 128
    run "$T" in.exr -o out.tx
    assert_rc 0 "mkmip"
    run testtex -res 32 32 -d uint8 -o tt.tif out.tx
    assert_rc 0 "testtex samples it: $(stderr_text)"
}

# Killed mid-write by any signal, even one no handler sees (SIGKILL), or by
# a CPU or file-size limit: the unfinished output was never visible, so
# nothing is left, and a later run finds nothing to clean up.
test_every_signal_mid_run_leaves_nothing() {
    make_color_exr in.exr 3000 3000
    snapshot
    # Linux's numbers (dash's kill -l does not translate names).
    signals="TERM:15 INT:2 HUP:1 QUIT:3 ALRM:14 USR1:10 USR2:12 XCPU:24 ABRT:6 SEGV:11 KILL:9"
    # AddressSanitizer keeps SIGSEGV for its report (and the tool keeps a
    # handler installed before main): nothing is left, but the exit differs.
    grep -q __asan_init "$T" && signals=$(echo "$signals" | sed 's/ SEGV:11//')
    for pair in $signals; do
        sig=${pair%:*} num=${pair#*:}
        # A background job starts with SIGINT and SIGQUIT ignored (and the
        # tool keeps what it inherits): give it the defaults.
        env --default-signal=INT,QUIT "$T" in.exr -o out.exr --filter lanczos3 2>"$CAP/err" &
        pid=$!
        wait_writing $pid || fail "SIG$sig: the run never started writing"
        kill -s "$sig" $pid
        wait $pid
        rc=$?
        assertEquals "SIG$sig: killed by it" $((128 + num)) "$rc"
        assertEquals "SIG$sig: nothing left" "" "$(new_files)"
    done
}

test_file_size_and_cpu_limits_leave_nothing() {
    make_color_exr in.exr 3000 3000
    snapshot
    # 1 MiB of file at most (ulimit -f counts 1024-byte blocks): SIGXFSZ.
    (ulimit -f 1024; exec "$T" in.exr -o out.exr 2>"$CAP/err")
    rc=$?
    assertNotEquals "the file-size limit stops it" 0 "$rc"
    assertEquals "file-size limit: nothing left" "" "$(new_files)"
    (ulimit -t 1; exec "$T" in.exr -o out.exr --filter lanczos3 --threads 2 2>"$CAP/err")
    rc=$?
    if [ $rc -ne 0 ]; then
        assertEquals "CPU limit: nothing left" "" "$(new_files)"
    fi
}

# nohup leaves SIGHUP ignored: the run must keep it ignored and finish.
test_an_ignored_sighup_stays_ignored() {
    make_color_exr in.exr 2000 2000
    (trap '' HUP; exec "$T" in.exr -o out.exr 2>"$CAP/err") &
    pid=$!
    wait_writing $pid
    kill -HUP $pid 2>/dev/null
    wait $pid
    rc=$?
    assertEquals "finished despite SIGHUP" 0 "$rc"
    assertTrue "a whole output" "iinfo out.exr >/dev/null"
}

# With SIGPIPE ignored a closed pipe is an error: exit 1, not a kill.
test_a_closed_pipe_with_sigpipe_ignored_exits_1() {
    make_color_exr in.exr 512 512
    rc=$( (trap '' PIPE; "$T" in.exr -o - 2>"$CAP/err"; echo $? >"$CAP/rc") | head -c 10 >/dev/null; cat "$CAP/rc")
    assertEquals "exit 1 on EPIPE" 1 "$rc"
    assert_stderr_contains "Broken pipe"
}

# Renaming the output's folder mid-run: the file is held by its descriptor
# and lands, whole, in the folder under its new name.
test_output_folder_renamed_mid_run() {
    make_color_exr in.exr 3000 3000
    mkdir d
    "$T" in.exr -o d/out.exr 2>"$CAP/err" &
    pid=$!
    ls -l /proc/$pid/fd >/dev/null 2>&1
    i=0
    while [ $i -lt 400 ] && ! ls -l "/proc/$pid/fd" 2>/dev/null | grep -q "$WORK/d/#"; do
        sleep 0.02; i=$((i + 1))
    done
    mv d e
    wait $pid
    rc=$?
    assertEquals "finished: $(stderr_text)" 0 "$rc"
    assertTrue "whole, in the renamed folder" "iinfo e/out.exr >/dev/null"
}

# The --levels files and the texture appear together or not at all: a
# level file that cannot be written leaves neither the texture nor the
# levels before it.
test_levels_and_texture_are_all_or_nothing() {
    make_color_exr in.exr 64 64
    mkdir lv
    chmod 755 lv
    touch lv/l3.exr && chmod 444 lv/l3.exr && chattr +i lv/l3.exr 2>/dev/null || startSkipping
    snapshot
    run "$T" in.exr -o out.exr --levels 'lv/l#.exr'
    chattr -i lv/l3.exr 2>/dev/null
    assert_clean_failure 1 mkmip
    assertEquals "only the old file in lv" "l3.exr" "$(ls -A lv)"
}

test_williams_layout_of_wide_and_tall_images() {
    for size in 6x1 2x1 64x32 1x64 64x1 3x17; do
        oiiotool --pattern noise "$size" 3 -d float -o "in$size.exr"
        run "$T" "in$size.exr" --layout williams -o "w$size.exr"
        assert_rc 0 "williams $size"
    done
}

test_normal_map_of_one_channel_is_refused() {
    oiiotool --pattern constant:color=0.5 8x8 1 -d float -o one.exr
    snapshot
    run "$T" --normal-map one.exr -o n.exr
    assert_clean_failure 1 mkmip
    assert_stderr_contains "needs x and y"
}

# Two-channel normal maps (bump2normal --two-channel, BC5-style) are taken
# with z rebuilt: every level as from the three-channel map of the same
# heights (it was "a normal map needs 3 channels").
test_two_channel_normal_maps_get_z_rebuilt() {
    oiiotool --pattern noise 32x32 1 -d float -o h.exr
    "$TEXKIT_BIN/bump2normal" h.exr --two-channel -o - | "$T" --normal-map - -o two.exr
    assertEquals "two-channel pipe" 0 "$?"
    "$TEXKIT_BIN/bump2normal" h.exr -o - | "$T" --normal-map - -o three.exr
    for l in 0 1 3 5; do
        oiiotool two.exr --selectmip $l -o a.exr
        oiiotool three.exr --selectmip $l -o b.exr
        assertTrue "level $l" "idiff -q -fail 2e-3 a.exr b.exr"
    done
}

test_levels_pattern_naming_the_input_is_refused() {
    make_color_exr lvl_0.exr 32 32
    refused_untouched mkmip "$T" lvl_0.exr --levels 'lvl_#.exr' -o t.exr
    assert_stderr_contains "lvl_0.exr"
    refused_untouched mkmip "$T" lvl_0.exr --levels 'x_#.exr' -o x_2.exr
}

# A MIP TIFF through a pipe holds every level (TIFF is written with seeks:
# it is built in memory, then streamed).
test_tiff_texture_to_a_pipe_has_every_level() {
    make_color_exr in.exr 300 200
    "$T" in.exr -o file.tx 2>/dev/null
    "$T" in.exr --format tx -o - 2>"$CAP/err" | cat >pipe.tx
    assertEquals "levels through a pipe" "$(iinfo -v file.tx | grep 'MIP-map levels')" \
        "$(iinfo -v pipe.tx | grep 'MIP-map levels')"
    assertTrue "nine levels" "iinfo -v pipe.tx | grep -q 'MIP-map levels: 300x200 150x100 75x50 37x25 18x12 9x6 4x3 2x1 1x1'"
    assertTrue "the same texels" "idiff -a -fail 0 file.tx pipe.tx >/dev/null"
}

# Per-level files hold the pyramid's texels, whatever the format (a PNG
# level's RGB once came out divided by the variance alpha).
test_level_files_hold_the_pyramid_texels() {
    make_color_exr h.exr 64 64
    "$TEXKIT_BIN/bump2normal" h.exr -d uint8 -o n.png 2>/dev/null
    run "$T" --normal-map --variance-alpha n.png -o rn.tx --levels 'rn_#.png'
    assert_rc 0 "mkmip --normal-map --variance-alpha --levels"
    for l in 0 1 3 6; do
        run oiiotool --iconfig oiio:UnassociatedAlpha 1 "rn_$l.png" -d float \
            --iconfig oiio:UnassociatedAlpha 1 rn.tx --subimage 0 --selectmip $l --diff
        assert_rc 0 "level $l: rn_$l.png = level $l of rn.tx"
    done
}

test_a_failed_texture_leaves_no_level_files() {
    make_color_exr in.exr 64 64
    snapshot
    run "$T" in.exr --levels 'l#.exr' -o no/such/folder/out.exr
    assert_clean_failure 1 mkmip
}

# Whatever the format, a read that does not deliver every texel is exit 1,
# never black texels: truncated SGI (RLE), DDS (DXT1) and PSD from
# ImageMagick, random bytes named .null.
test_truncated_files_of_every_format_exit_1() {
    [ -x /usr/bin/convert ] || fail "ImageMagick missing: run scripts/install-deps.sh"
    oiiotool --pattern noise 128x128 3 -d uint8 -o src.png
    /usr/bin/convert src.png -compress RLE full.sgi
    /usr/bin/convert src.png -define dds:compression=dxt1 full.dds
    /usr/bin/convert src.png -compress RLE full.psd
    head -c 500 /dev/urandom >noise.null
    for f in sgi dds psd; do
        run "$T" "full.$f" -o "ok_$f.exr"
        assert_rc 0 "the whole .$f reads"
        head -c $(($(wc -c <"full.$f") / 2)) "full.$f" >"cut.$f"
    done
    snapshot
    for f in cut.sgi cut.dds cut.psd noise.null; do
        run "$T" "$f" -o out.exr
        assert_clean_failure 1 mkmip
    done
}

test_tile_takes_two_sizes_and_help_says_so_plainly() {
    make_color_exr in.exr 32 32
    assertFalse "no CLI11 leftovers in --help" "'$T' --help | grep -q -e ' x 2' -e 'INT in \['"
    snapshot
    run "$T" in.exr --tile 32 -o out.exr
    assert_clean_failure 2 mkmip
    run "$T" in.exr --tile 32 16 -o out.exr
    assert_rc 0 "--tile 32 16"
    assertTrue "32x16 tiles" "iinfo -v out.exr | grep -q 'tile size: 32 x 16'"
}

# A value past a half's range, stored as half, saturates to 65504 in every
# level (it was Inf), as nvcompress and texconv store it.
test_half_output_saturates_at_65504() {
    oiiotool --pattern constant:color=1e5,2,-1e6 16x16 3 -d float -o big.exr
    run "$T" big.exr -d half -o big_half.exr
    assert_rc 0 "-d half"
    assertEquals "NaN/Inf values" 0 "$(nonfinite_count big_half.exr)"
    for l in 0 4; do
        oiiotool big_half.exr --selectmip $l -o level.exr
        px=$(oiiotool --dumpdata level.exr | sed -n 2p)
        assertContains "level $l: 65504, 2, -65504 ($px)" "$px" "65504.0"
        assertContains "level $l: -65504 ($px)" "$px" "-65504.0"
    done
    run "$T" big.exr --gpu-format rgba16f -o big.ktx2
    assert_rc 0 "rgba16f"
    run "$T" big.ktx2 -o back.exr
    assertEquals "rgba16f: NaN/Inf values" 0 "$(nonfinite_count back.exr)"
}

# level_alpha_stats FILE LEVEL REF: "N COVERAGE MAXDEV" of a level: its
# texels, the share with alpha > REF, and the largest |G - 0.6| where
# alpha > 0.01 (tests/data/alpha/leaf.png's colour is G = 0.6 wherever it
# has any alpha).
level_alpha_stats() { # FILE LEVEL REF: a .tx keeps its straight colour
    oiiotool --iconfig oiio:UnassociatedAlpha 1 "$1" --selectmip "$2" -o level.exr
    oiiotool --dumpdata level.exr | awk -v r="$3" 'NR > 1 { n++; a = $NF + 0; if (a > r) k++;
        if (a > 0.01) { d = $(NF - 2) - 0.6; if (d < 0) d = -d; if (d > m) m = d } }
        END { printf "%d %.4f %.5f", n, k / n, m }'
}

# Straight alpha: colour is filtered weighted by alpha, so the partly
# covered texels of lower levels keep the colour (G 0.6; plain filtering
# gave 0.31 to 0.55: dark fringes), and opaque RGBA is filtered exactly as
# RGB is. (A float .tx keeps the straight colour, as unassociated alpha.)
test_colour_is_filtered_weighted_by_alpha() {
    cp "$TEXKIT_SOURCE/tests/data/alpha/leaf.png" .
    run "$T" leaf.png -d half -o leaf.tx -v
    assert_rc 0 "leaf.png"
    assert_stderr_contains "colour weighted by alpha"
    for l in 1 2 3; do
        set -- $(level_alpha_stats leaf.tx $l 0.5)
        assertTrue "level $l: |G - 0.6| at most $3 where alpha > 0.01" \
            "awk 'BEGIN { exit !($3 < 0.002) }'"
    done
    oiiotool --pattern noise 64x64 3 -d uint8 -o rgb.png
    oiiotool rgb.png --pattern constant:color=1 64x64 1 --chappend --chnames R,G,B,A \
        -d uint8 -o rgba.png
    "$T" rgb.png -o rgb.exr
    "$T" rgba.png -o rgba.exr
    for l in 0 1 3 6; do
        oiiotool rgb.exr --selectmip $l -o a.exr
        oiiotool rgba.exr --selectmip $l --ch R,G,B -o b.exr
        assertTrue "opaque RGBA level $l equals RGB" "idiff -q -fail 0 a.exr b.exr"
    done
}

# --alpha-coverage REF keeps the share of texels an alpha test at REF
# passes within 1% (or one texel) of level 0's at every level; without it
# the foliage thins out (0.20 at level 0, 0.03 at level 3).
test_alpha_coverage_is_kept_down_the_chain() {
    cp "$TEXKIT_SOURCE/tests/data/alpha/leaf.png" .
    run "$T" leaf.png -d half -o plain.tx
    run "$T" leaf.png -d half -o kept.tx --alpha-coverage 0.5 -v
    assert_rc 0 "--alpha-coverage 0.5"
    assert_stderr_contains "alpha-test coverage at 0.500 kept"
    set -- $(level_alpha_stats plain.tx 0 0.5)
    c0=$2
    set -- $(level_alpha_stats plain.tx 3 0.5)
    assertTrue "without it, level 3 drifts ($2 against $c0)" \
        "awk 'BEGIN { d = $2 - $c0; exit !(d > 0.05 || d < -0.05) }'"
    for l in 1 2 3 4 5 6; do
        set -- $(level_alpha_stats kept.tx $l 0.5)
        assertTrue "level $l ($1 texels): coverage $2 against level 0's $c0" \
            "awk 'BEGIN { d = $2 - $c0; if (d < 0) d = -d; t = 1 / $1; if (t < 0.01) t = 0.01; exit !(d <= t + 1e-9) }'"
    done
    # The colour stays the alpha-weighted mean, and level 0 is untouched.
    set -- $(level_alpha_stats kept.tx 2 0.5)
    assertTrue "level 2 colour |G - 0.6| $3" "awk 'BEGIN { exit !($3 < 0.002) }'"
    oiiotool plain.tx --selectmip 0 -o p0.exr
    oiiotool kept.tx --selectmip 0 -o k0.exr
    assertTrue "level 0 unchanged" "idiff -q -fail 0 p0.exr k0.exr"
    refused_untouched mkmip "$T" leaf.png -o x.exr --alpha-coverage 1
    oiiotool --pattern noise 8x8 3 -d uint8 -o rgb.png
    snapshot
    run "$T" rgb.png -o x.exr --alpha-coverage 0.5
    assert_clean_failure 1 mkmip
    assert_stderr_contains "no alpha channel"
}

# --premultiplied stores colour times alpha, and KTX2 says so.
test_premultiplied_output() {
    cp "$TEXKIT_SOURCE/tests/data/alpha/leaf.png" .
    # In linear light (--linear), where premultiplying is defined.
    run "$T" leaf.png -o pre.tx --premultiplied --nomipmap --linear -d float
    assert_rc 0 "--premultiplied"
    "$T" leaf.png -o straight.tx --nomipmap --linear -d float
    oiiotool --iconfig oiio:UnassociatedAlpha 1 straight.tx --ch R,G,B straight.tx --ch A,A,A \
        --mul -o want_rgb.exr
    oiiotool pre.tx --ch R,G,B -o got_rgb.exr
    assertTrue "colour times alpha" "idiff -q -fail 1e-6 got_rgb.exr want_rgb.exr"
    # An EXR holds premultiplied colour by its rule: so without asking, and
    # what texkit reads back from it says premultiplied.
    run "$T" leaf.png -o pre.exr --nomipmap --linear -d float -v
    assert_stderr_contains "stored premultiplied"
    oiiotool pre.exr --ch R,G,B -o exr_rgb.exr
    assertTrue "EXR: colour times alpha" "idiff -q -fail 1e-6 exr_rgb.exr want_rgb.exr"
    if [ -d "$TEXKIT_SOURCE/tests/node/node_modules/ktx-parse" ]; then
        "$T" leaf.png -o pre.ktx2 --premultiplied
        "$T" leaf.png -o straight.ktx2
        assertEquals "DFD flags, premultiplied" "flags 1" \
            "$(node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" pre.ktx2 | grep '^flags ')"
        assertEquals "DFD flags, straight" "flags 0" \
            "$(node "$TEXKIT_SOURCE/tests/node/ktx2-info.mjs" straight.ktx2 | grep '^flags ')"
    fi
}

# --linear from 8-bit colour keeps floats (half; TIFF stores them as
# float): uint8 linear light banded the darks (distinct codes 188 -> 123);
# -d uint8 still stores uint8.
test_linear_from_8_bit_keeps_half_floats() {
    oiiotool --pattern fill:left=0,0,0:right=1,1,1 256x4 3 -d uint8 -o ramp.png
    run "$T" --linear ramp.png -o lin.tx -v
    assert_rc 0 "--linear"
    assertTrue "floats, not uint8: $(iinfo lin.tx)" "iinfo lin.tx | grep -q -e half -e float"
    assert_stderr_contains "--linear: half floats"
    run "$T" --linear ramp.png -d uint8 -o lin8.tx
    assertTrue "-d uint8 kept" "iinfo lin8.tx | grep -q uint8"
}

# A normal map with --variance-alpha keeps its variance in a GPU file:
# BC7 by default (BC5 dropped alpha silently); BC5 asked for is refused.
test_variance_alpha_goes_to_a_format_with_alpha() {
    oiiotool --pattern noise 32x32 1 -d float -o h.exr
    "$TEXKIT_BIN/bump2normal" h.exr -o n.exr
    run "$T" --normal-map --variance-alpha n.exr -o n.ktx2 -v
    assert_rc 0 "--variance-alpha to KTX2"
    assert_stderr_contains "KTX2 bc7,"
    refused_untouched mkmip "$T" --normal-map --variance-alpha n.exr -o m.ktx2 --gpu-format bc5
    assert_stderr_contains "no alpha for --variance-alpha"
}

# --resize pow2|mult4|WxH resamples level 0 with the MIP filter first; a
# block format on a size that is not a multiple of 4 says so with -v.
test_resize_to_block_friendly_sizes() {
    oiiotool --pattern noise 161x161 3 -d uint8 -o odd.png
    run "$T" odd.png -o odd.ktx2 -v
    assert_stderr_contains "161x161 is not a multiple of the 4x4 block"
    for r in mult4:164 pow2:256 100x60:100; do
        run "$T" odd.png --resize "${r%%:*}" -o r.exr -v
        assert_rc 0 "--resize ${r%%:*}"
        assertTrue "--resize ${r%%:*}: $(iinfo r.exr)" "iinfo r.exr | grep -q ': *${r##*:} x'"
    done
    # A constant stays constant through the resize (the filter's weights).
    oiiotool --pattern constant:color=0.25,0.5,0.75 161x161 3 -d float -o c.exr
    "$T" c.exr --resize pow2 --filter lanczos3 -o c256.exr
    assertEquals "constant through lanczos3 resize" \
        "0.250000 0.500000 0.750000" \
        "$(oiiotool --stats c256.exr | sed -n 's/^ *Stats Min: *\([^ ]*\) \([^ ]*\) \([^ ]*\).*/\1 \2 \3/p')"
    refused_untouched mkmip "$T" odd.png --resize 0x5 -o r.exr
}

# maketx's detections: an all-1 alpha is dropped, grey RGB becomes one
# channel, one colour becomes one tile; the texels stay what they were.
test_opaque_monochrome_and_constant_detection() {
    oiiotool --pattern noise 64x64 3 -d uint8 -o rgb.png
    oiiotool rgb.png --pattern constant:color=1 64x64 1 --chappend --chnames R,G,B,A \
        -d uint8 -o rgba.png
    run "$T" rgba.png --opaque-detect -o o.tx
    assert_rc 0 "--opaque-detect"
    assertTrue "3 channels: $(iinfo o.tx)" "iinfo o.tx | grep -q '3 channel'"
    "$T" rgb.png -o rgb.tx
    assertTrue "the RGB texels" "idiff -q -fail 0 o.tx rgb.tx"
    oiiotool rgba.png --ch R,G,B,A=0.5 -d uint8 -o half_alpha.png
    "$T" half_alpha.png --opaque-detect -o h.tx
    assertTrue "alpha below 1 kept" "iinfo h.tx | grep -q '4 channel'"
    oiiotool --pattern noise:mono=1 64x64 3 -d uint8 -o grey.png
    run "$T" grey.png --monochrome-detect -o g.tx
    assertTrue "1 channel: $(iinfo g.tx)" "iinfo g.tx | grep -q '1 channel'"
    "$T" grey.png -o g3.tx
    oiiotool g3.tx --ch R -o g3r.tif
    oiiotool g.tx -o g1.tif
    assertTrue "the grey texels" "idiff -q -fail 0 g1.tif g3r.tif"
    run "$T" rgb.png --monochrome-detect -o c.tx
    assertTrue "colour kept" "iinfo c.tx | grep -q '3 channel'"
    oiiotool --pattern constant:color=0.2,0.4,0.6 256x256 3 -d uint8 -o k.png
    run "$T" k.png --constant-color-detect -o k.tx
    assertTrue "one 64x64 tile: $(iinfo k.tx)" "iinfo k.tx | grep -q '64 x *64'"
    assertEquals "the colour" "51 102 153" \
        "$(oiiotool --dumpdata k.tx | sed -n '2s/.*: \([0-9]*\) \([0-9]*\) \([0-9]*\) .*/\1 \2 \3/p')"
}

test_clamp_bounds_colour_and_keeps_the_rest() {
    # Red from -0.01 to 100, green 0.5, blue 0.2 to 2: --clamp lifts the
    # negatives to 0 (BC6H needs no sign then), --clamp-max 50 caps the
    # sun; green is untouched.
    oiiotool --pattern fill:top=-0.01,0.5,2:bottom=100,0.5,0.2 64x32 3 -d float -o neg.exr
    run "$T" neg.exr -o n.ktx2 -v
    assert_stderr_contains "negatives down to -0.01"
    run "$T" neg.exr --clamp --clamp-max 50 --nomipmap -d float -o c.exr
    assert_rc 0 "--clamp --clamp-max"
    assertEquals "min" "0.000000 0.500000 0.200000" \
        "$(oiiotool --stats c.exr | sed -n 's/^ *Stats Min: *\([-0-9. ]*[0-9]\).*/\1/p')"
    assertEquals "max" "50.000000 0.500000 2.000000" \
        "$(oiiotool --stats c.exr | sed -n 's/^ *Stats Max: *\([-0-9. ]*[0-9]\).*/\1/p')"
    oiiotool neg.exr --clamp:min=0,0,0:max=50,50,50 -o want.exr
    assertTrue "as oiiotool --clamp" "idiff -q -fail 0 c.exr want.exr"
    run "$T" neg.exr --clamp -o c.ktx2 -v
    assert_stderr_contains "format bc6h (float"
    run "$T" neg.exr --clamp-max 0 -o x.exr
    assert_rc 2 "--clamp-max 0"
}

test_colorconvert_matches_oiiotool_and_refuses_what_it_cannot_store() {
    # An OCIO config with ACEScg as a matrix from linear Rec.709 (and sRGB,
    # which oiiotool needs there; texkit's own is IEC 61966-2-1's curve).
    {
        printf 'ocio_profile_version: 2\nroles:\n  default: linear\n  scene_linear: linear\n'
        printf 'colorspaces:\n  - !<ColorSpace>\n    name: linear\n'
        printf '  - !<ColorSpace>\n    name: sRGB\n    from_scene_reference: '
        printf '!<ExponentWithLinearTransform> {gamma: 2.4, offset: 0.055, direction: inverse}\n'
        printf '  - !<ColorSpace>\n    name: ACEScg\n    from_scene_reference: '
        printf '!<MatrixTransform> {matrix: [0.6131, 0.3395, 0.0474, 0, 0.0702, 0.9164, '
        printf '0.0134, 0, 0.0206, 0.1096, 0.8698, 0, 0, 0, 0, 1]}\n'
    } >aces.ocio
    oiiotool --pattern fill:topleft=0.1,0.2,0.9:topright=1,0.5,0:bottomleft=0,0,0:bottomright=0.6,0.6,0.6 \
        64x64 3 -d uint8 -o c.png
    run "$T" c.png --colorconfig aces.ocio --colorconvert sRGB ACEScg -o a.exr
    assert_rc 0 "--colorconvert sRGB ACEScg"
    assertTrue "tagged ACEScg" "iinfo -v a.exr | grep -q 'oiio:ColorSpace: \"ACEScg\"'"
    assertTrue "half floats" "iinfo a.exr | grep -q half"
    oiiotool --colorconfig aces.ocio c.png --colorconvert sRGB ACEScg -d half -o want.exr
    assertTrue "level 0 as oiiotool's, within a half's step" \
        "idiff -q -fail 2.5e-4 -warn 2.5e-4 a.exr want.exr"
    run "$T" c.png --colorconfig aces.ocio --colorconvert sRGB ACEScg -o a.ktx2
    assert_rc 2 "ACEScg in a GPU texture"
    assert_stderr_contains "holds sRGB or linear colour"
    run "$T" c.png --colorconfig aces.ocio --colorconvert sRGB NoSuch -o x.exr
    assert_rc 2 "an unknown OUT"
    run "$T" c.png --colorconvert sRGB -o x.exr
    assert_rc 2 "one colour space"
    assertTrue "nothing written" "[ ! -e x.exr ]"
}

test_unpremult_stores_straight_colour() {
    # Premultiplied EXR: colour 0.3 * alpha, alpha from 0 to 1.
    oiiotool --pattern fill:left=0,0,0,0:right=0.3,0.3,0.3,1 64x64 4 -d float -o p.exr
    run "$T" p.exr --unpremult --nomipmap -d float -o s.exr
    assert_rc 0 "--unpremult"
    oiiotool p.exr --unpremult -o want.exr
    assertTrue "colour / alpha, as oiiotool --unpremult" \
        "idiff -q -fail 1e-6 -warn 1e-6 s.exr want.exr"
    run "$T" p.exr --unpremult --premultiplied -o x.exr
    assert_rc 2 "both"
    make_color_png rgb.png 8 8
    run "$T" rgb.png --unpremult -o x.exr
    assert_rc 1 "no alpha"
    assert_stderr_contains "has no alpha channel for --unpremult"
}

test_pack_builds_an_orm_channel_by_channel() {
    oiiotool --pattern noise:type=uniform:min=0:max=1 64x64 1 -d uint8 -o ao.png
    oiiotool --pattern noise:type=uniform:min=0:max=1:seed=3 64x64 1 -d uint8 -o rough.png
    oiiotool --pattern noise:type=uniform:min=0:max=1:seed=5 64x64 3 -d uint8 -o rgb.png
    run "$T" --pack ao.png rough.png rgb.png:b --levels 'orm#.tif' -o orm.tx
    assert_rc 0 "--pack"
    "$T" ao.png --levels 'ao#.tif' -o ao.tx
    "$T" rough.png --levels 'rough#.tif' -o rough.tx
    oiiotool rgb.png --ch B -o b.png
    "$T" b.png --data --levels 'b#.tif' -o b.tx
    for l in 0 3 6; do
        for c in R:ao G:rough B:b; do
            oiiotool "orm$l.tif" --ch "${c%%:*}" -o ch.tif
            assertTrue "level $l channel $c" "idiff -q -fail 0 ch.tif ${c#*:}$l.tif"
        done
    done
    run "$T" --pack ao.png rough.png 1 -o k.tx
    oiiotool --stats k.tx | sed -n 's/^ *Stats M[axin]*: *[0-9.]* [0-9.]* \([0-9.]*\).*/\1/p' >mm
    assertEquals "a constant channel: blue's min and max" "255 255 " "$(awk '{ printf "%.0f ", $1 }' mm)"
    oiiotool --pattern constant:color=0.5 32x32 1 -d uint8 -o small.png
    run "$T" --pack ao.png small.png -o x.tx
    assert_rc 1 "sizes differ"
    assert_stderr_contains "must be the same size"
    run "$T" --pack ao.png rough.png:g -o x.tx
    assert_rc 1 "no green"
    run "$T" ao.png --pack ao.png rough.png -o x.tx
    assert_rc 2 "both an input and --pack"
    assertTrue "nothing written" "[ ! -e x.tx ]"
}

test_swizzle_selects_and_sets_channels() {
    make_color_png c.png 32 16
    run "$T" c.png --swizzle bgr1 --nomipmap -o s.tif
    assert_rc 0 "--swizzle bgr1"
    oiiotool c.png --ch B,G,R,A=1.0 -o want.tif
    assertTrue "as oiiotool --ch B,G,R,A=1" "idiff -q -fail 0 s.tif want.tif"
    run "$T" c.png --swizzle rrr1 --nomipmap -o r.tif
    oiiotool c.png --ch R,R,R,A=1.0 -o want.tif
    assertTrue "rrr1" "idiff -q -fail 0 r.tif want.tif"
    run "$T" c.png --swizzle rgba -o x.tif
    assert_rc 1 "no alpha to take"
    assert_stderr_contains "asks for its a channel"
    run "$T" c.png --swizzle rq -o x.tif
    assert_rc 2 "q"
}

test_hash_names_equal_textures_alike() {
    make_color_png c.png 64 32
    oiiotool c.png -o c.tga
    sha() { iinfo -v "$1" | sed -n 's/^ *oiio:SHA-1: "\([0-9A-F]*\)"$/\1/p'; }
    run "$T" c.png --hash -o a.tx
    assert_rc 0 "--hash"
    a=$(sha a.tx)
    assertEquals "OIIO reads a 40-digit SHA-1: $(iinfo -v a.tx)" 40 "${#a}"
    "$T" c.tga --hash -o b.tx
    "$T" --hash --threads 1 c.png --levels 'l#.tif' -o c.tx
    run_stdin c.png "$T" - --hash -o d.tx
    assertEquals "same texels from TGA" "$a" "$(sha b.tx)"
    assertEquals "one thread, in memory" "$a" "$(sha c.tx)"
    assertEquals "from a pipe" "$a" "$(sha d.tx)"
    "$T" c.png --hash --filter lanczos3 -o e.tx
    assertNotEquals "another filter" "$a" "$(sha e.tx)"
    "$T" c.png --hash --wrap periodic -o f.tx
    assertNotEquals "another wrap" "$a" "$(sha f.tx)"
    "$T" c.png --hash -o e.exr
    e=$(sha e.exr)
    assertEquals "EXR too" 40 "${#e}"
    "$T" c.png -o n.tx
    assertEquals "none unless asked" "" "$(sha n.tx)"
    run "$T" c.png --hash -o x.ktx2
    assert_rc 2 "a GPU file"
}

test_udim_sets_convert_every_tile_or_none() {
    for t in 1001 1002 1011; do
        oiiotool --pattern noise:seed=$t 64x32 3 -d uint8 -o "a.$t.png"
    done
    run "$T" 'a.<UDIM>.png' -o 'a.<UDIM>.tx' -v
    assert_rc 0 "a UDIM set"
    assert_stderr_contains "3 tiles, 1001 to 1011"
    for t in 1001 1002 1011; do
        "$T" "a.$t.png" -o one.tx
        assertTrue "tile $t as converted alone" "idiff -q -fail 0 a.$t.tx one.tx"
    done
    run "$T" 'a.%(UDIM)d.png' --levels 'l.%(UDIM)d.#.exr' -o 'b._MAPID_.exr'
    assert_rc 0 "Houdini's and RenderMan's spellings"
    assertTrue "tile 1011, level 2" "[ -f b.1011.exr ] && [ -f l.1011.2.exr ]"
    # A damaged tile: nothing of the set is written, the old tiles stay.
    cp a.1002.tx old.tx
    head -c 300 a.1002.png >a.1003.png
    run "$T" 'a.<UDIM>.png' -o 'a.<UDIM>.tx' --filter lanczos3
    assert_rc 1 "a damaged tile"
    assert_stderr_contains "a.1003.png"
    assertTrue "the old tile 1002 kept" "cmp -s a.1002.tx old.tx"
    assertTrue "no tile 1003" "[ ! -e a.1003.tx ]"
    rm a.1003.png
    run "$T" 'a.<UDIM>.png' -o one.tx
    assert_rc 2 "one output for a set"
    run "$T" 'none.<UDIM>.png' -o 'none.<UDIM>.tx'
    assert_rc 1 "no tiles"
    assert_stderr_contains "no UDIM tile matches"
}

run_shunit2
