#!/bin/sh
# Builds the libFuzzer target with clang (build-fuzz/, or $TEXKIT_BUILD_DIR)
# and runs its smoke test: FUZZ_SECONDS (default 60) of fuzzing from seeds.
#   sh scripts/fuzz.sh            (from the repository root, as root on Debian 12)
# For a longer run: build-fuzz/bin/texkit_fuzz -max_total_time=3600 DIR
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh --fuzz
BUILD=${TEXKIT_BUILD_DIR:-build-fuzz}
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTEXKIT_FUZZ=ON -DTEXKIT_BUILD_TESTS=OFF >/dev/null
cmake --build "$BUILD" -j "$(nproc)" --target texkit_fuzz
cd "$BUILD"
ctest --output-on-failure -L fuzz
