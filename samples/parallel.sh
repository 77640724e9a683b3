#!/bin/sh
# The samples asset set fanned out over machines with GNU parallel, level
# by level (samples/Makefile's LEVEL1..4): each job is `make TARGET` on
# whichever machine parallel picks, so the recipes, and the bytes, are the
# make build's. The machines share this folder (NFS or the like, mounted
# at the same path) and have texkit at the same TEXKIT_BIN.
#   sh samples/parallel.sh                       (local: -S :)
#   HOSTS=farm1,farm2,: sh samples/parallel.sh   (parallel --sshlogin)
#   OUT=out TEXKIT_BIN=../build/bin              (as for make)
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
HOSTS=${HOSTS:-:}
OUT=${OUT:-out}
TEXKIT_BIN=${TEXKIT_BIN:-$HERE/../build/bin}
command -v parallel >/dev/null || { echo "parallel.sh: needs GNU parallel (apt-get install parallel)" >&2; exit 1; }
# parallel keeps its state in $PARALLEL_HOME (default ~/.parallel): a folder
# of our own, so a CI user without a home works too.
if [ -z "${PARALLEL_HOME:-}" ]; then
    PARALLEL_HOME=$(mktemp -d "${TMPDIR:-/tmp}/texkit-parallel.XXXXXX")
    export PARALLEL_HOME
    trap 'rm -rf "$PARALLEL_HOME"' EXIT
fi
for level in 1 2 3 4; do
    make -s -C "$HERE" OUT="$OUT" "print-LEVEL$level" | tr ' ' '\n' | grep . |
        parallel --will-cite --halt now,fail=1 -S "$HOSTS" \
            make -s -C "$HERE" OUT="$OUT" TEXKIT_BIN="$TEXKIT_BIN" {}
done
