#!/bin/sh
# Installs every Debian 12 package texkit needs to build, test and benchmark.
# Idempotent: packages already present are left alone. Must run as root.
set -eu
# --bench adds the peer tools the benchmarks in bench/ run side by side;
# --fuzz the clang and libFuzzer that scripts/fuzz.sh builds with;
# --format the clang-format that scripts/format.sh checks the style with.
BENCH_PACKAGES="openexr ffmpeg povray"
FUZZ_PACKAGES="clang libclang-rt-14-dev"
FORMAT_PACKAGES="clang-format"
PACKAGES="
  cmake g++ make pkg-config git ca-certificates
  libopenimageio-dev openimageio-tools
  libopenexr-dev libimath-dev openexr libpng-dev libjpeg-dev libtiff-dev libdeflate-dev libzstd-dev
  libopencolorio-dev
  libcgal-dev libgmp-dev libmpfr-dev
  libsquish-dev libastcenc-dev astcenc
  libcli11-dev nlohmann-json3-dev
  libgtest-dev shunit2 parallel imagemagick time libnvtt-bin strace
  groff-base
  libegl-mesa0 libgl1-mesa-dri libegl-dev libgles-dev
  libfilament-tools
"
for opt in "$@"; do
  case $opt in
  --bench) PACKAGES="$PACKAGES $BENCH_PACKAGES" ;;
  --fuzz) PACKAGES="$PACKAGES $FUZZ_PACKAGES" ;;
  --format) PACKAGES="$PACKAGES $FORMAT_PACKAGES" ;;
  *) echo "install-deps: unknown option $opt (use --bench, --fuzz, --format)" >&2; exit 2 ;;
  esac
done
# tests/node: ktx-parse, three, Babylon.js, the glTF validator, at the
# versions its package-lock.json pins (again when the lock is newer than
# what npm installed).
node_packages() {
  node_dir="$(dirname "$0")/../tests/node"
  if [ ! -f "$node_dir/node_modules/.package-lock.json" ] \
    || [ "$node_dir/package-lock.json" -nt "$node_dir/node_modules/.package-lock.json" ]; then
    echo "install-deps: npm ci in tests/node (ktx-parse, three, Babylon.js, gltf-validator)"
    (cd "$node_dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  fi
}
missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
# Node.js and npm run the tests' independent KTX2 reader (ktx-parse); a
# machine with its own Node.js keeps it.
command -v node >/dev/null 2>&1 || missing="$missing nodejs"
command -v npm >/dev/null 2>&1 || missing="$missing npm"
if [ -z "$missing" ]; then
  echo "install-deps: all packages present"
  node_packages
  exit 0
fi
if [ "$(id -u)" != 0 ]; then
  echo "install-deps: missing packages:$missing; run as root (or with sudo)" >&2
  exit 1
fi
echo "install-deps: installing$missing"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# shellcheck disable=SC2086
apt-get install -y -qq --no-install-recommends $missing >/dev/null
node_packages
