#!/bin/sh
# Checks that every C++ file is formatted as .clang-format says (Debian 12's
# clang-format 14); with --fix, formats them in place.
#   sh scripts/format.sh [--fix]     (from a git checkout)
set -eu
cd "$(dirname "$0")/.."
sh scripts/install-deps.sh --format
files=$(git ls-files '*.cpp' '*.h')
if [ "${1:-}" = --fix ]; then
    # shellcheck disable=SC2086
    clang-format -i $files
    exit 0
fi
# shellcheck disable=SC2086
clang-format --dry-run --Werror $files || {
    echo "format: files differ from .clang-format; run sh scripts/format.sh --fix" >&2
    exit 1
}
echo "format: $(echo "$files" | wc -w) files as .clang-format says"
