#!/bin/sh
# The samples Makefile builds, builds nothing the second time, and leaves no
# target behind when a step fails.
. "$(dirname "$0")/lib.sh"
SAMPLES="${TEXKIT_SOURCE:?}/samples"

test_samples_build_and_are_up_to_date_after() {
    cp "$SAMPLES/Makefile" .
    run make -j2 TEXKIT_BIN="$TEXKIT_BIN" OUT=out
    assert_rc 0 "make samples: $(tail -5 "$CAP/err")"
    for f in bricks.tx photo.exr bricks-pyramid.png bumps-normal.tx bumps-normal.png bricks.sat.exr \
             sky-cube.exr sky-diffuse.exr sky-ball.png horizon-ewa-vs-exact.png \
             horizon-filters.png contact-sheet.png texrender-sheet.png teapot-displaced.exr \
             ball-rough.exr; do
        assertTrue "samples made $f" "[ -s out/$f ]"
    done
    run make -q TEXKIT_BIN="$TEXKIT_BIN" OUT=out
    assert_rc 0 "nothing to rebuild"
}

test_launcher_variable_gives_the_same_bytes() {
    # TEXKIT_RUN is what a build farm's launcher fills in; here a wrapper
    # that logs each command and runs it. Outputs must equal a plain build
    # byte for byte (no paths, no clock in them).
    cp "$SAMPLES/Makefile" .
    printf '#!/bin/sh\necho "$*" >>launched.log\nexec "$@"\n' >launch.sh
    chmod +x launch.sh
    run make -j2 TEXKIT_BIN="$TEXKIT_BIN" OUT=plain
    assert_rc 0 "plain build"
    run make -j2 TEXKIT_BIN="$TEXKIT_BIN" OUT=farm TEXKIT_RUN="$WORK/launch.sh"
    assert_rc 0 "launcher build: $(tail -3 "$CAP/err")"
    assertTrue "the launcher ran texkit" "grep -q mkmip launched.log"
    # texkit's outputs (oiiotool stamps the generated sources with the clock).
    for f in bricks.tx photo.exr bumps-normal.tx bumps-normal.png bricks.sat.exr \
             bricks-pyramid.png sky-cube.exr sky-ggx.exr horizon-ewa.exr horizon-exact.exr \
             plane-ewa.exr teapot-displaced.exr ball-rough.exr ball-cloud.exr; do
        assertTrue "farm/$f equals plain/$f" "cmp -s plain/$f farm/$f"
    done
}

test_gnu_parallel_fan_out_equals_the_make_build() {
    # samples/parallel.sh hands each level's targets to GNU parallel; -S :
    # is the local machine standing in for a list of --sshlogin hosts.
    have parallel || startSkipping
    cp "$SAMPLES/Makefile" "$SAMPLES/parallel.sh" .
    run make -j2 TEXKIT_BIN="$TEXKIT_BIN" OUT=plain
    assert_rc 0 "make build"
    HOSTS=: OUT=fan TEXKIT_BIN="$TEXKIT_BIN" run sh ./parallel.sh
    assert_rc 0 "parallel build: $(tail -3 "$CAP/err")"
    for f in bricks.tx photo.exr bumps-normal.tx bumps-normal.png bricks.sat.exr \
             bricks-pyramid.png sky-cube.exr sky-latlong.exr sky-diffuse.exr sky-ggx.exr \
             sky-ball.png horizon-ewa-vs-exact.png horizon-exact.exr; do
        assertTrue "fan/$f equals plain/$f" "cmp -s plain/$f fan/$f"
    done
    assertTrue "the contact sheet too" "[ -s fan/contact-sheet.png ]"
    run make -q TEXKIT_BIN="$TEXKIT_BIN" OUT=fan
    assert_rc 0 "nothing left for make to do"
}

test_failed_step_leaves_no_target() {
    cp "$SAMPLES/Makefile" .
    mkdir -p out
    printf 'not an image\n' >out/bricks.png
    touch out/bricks.png
    run make TEXKIT_BIN="$TEXKIT_BIN" OUT=out out/bricks.tx
    assertNotEquals "make fails" 0 "$RC"
    assertFalse "no target left" "[ -e out/bricks.tx ]"
}

run_shunit2
