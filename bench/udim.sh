#!/bin/sh
# A UDIM set through mkmip in one run, against maketx and mkmip once per
# tile through make -j2 (how asset builds run them), on the same ten
# 1024x1024 8-bit PNG tiles to .tx.
#   sh bench/udim.sh            (RUNS=5 for steadier medians)
. "$(dirname "$0")/lib.sh"
need maketx oiiotool idiff make
TILES="1001 1002 1003 1004 1005 1011 1012 1013 1014 1015"
D="$BENCH_TMP/udim"
mkdir -p "$D"
for t in $TILES; do
    oiiotool --pattern noise:seed="$t" 1024x1024 3 -d uint8 -o "$D/albedo.$t.png"
done
rules() { # TOOL SUFFIX: a Makefile converting every tile
    printf 'all:'
    for t in $TILES; do printf ' albedo.%s.%s.tx' "$t" "$2"; done
    printf '\n%%.%s.tx: %%.png\n\t%s $< -o $@\n' "$2" "$1"
}
rules maketx m >"$D/maketx.mk"
rules "$TEXKIT_BIN/mkmip" k >"$D/mkmip.mk"
clean() { rm -f "$D"/*.tx; }

echo "UDIM set of 10 tiles, 1024x1024 8-bit PNG -> .tx, median of $RUNS"
echo "machine: $(machine)"
printf '%-34s %9s\n' "command" "seconds"
measure "maketx, make -j2" sh -c "rm -f '$D'/*.m.tx; make -s -j2 -C '$D' -f maketx.mk"
printf '%-34s %9s\n' "maketx per tile, make -j2" "$SECONDS_MEDIAN"; mk_s=$SECONDS_MEDIAN
measure "mkmip, make -j2" sh -c "rm -f '$D'/*.k.tx; make -s -j2 -C '$D' -f mkmip.mk"
printf '%-34s %9s\n' "mkmip per tile, make -j2" "$SECONDS_MEDIAN"; mp_s=$SECONDS_MEDIAN
measure "mkmip set" "$TEXKIT_BIN/mkmip" "$D/albedo.<UDIM>.png" -o "$D/albedo.<UDIM>.tx"
printf '%-34s %9s\n' "mkmip 'albedo.<UDIM>.png' (one run)" "$SECONDS_MEDIAN"; set_s=$SECONDS_MEDIAN
same=yes
for t in $TILES; do
    idiff -q -fail 0 "$D/albedo.$t.tx" "$D/albedo.$t.k.tx" >/dev/null 2>&1 || same=NO
done
echo
echo "the set in one run is $(ratio "$mk_s" "$set_s")x faster than maketx per tile through make -j2 (goal >= 1), $(ratio "$mp_s" "$set_s")x mkmip per tile"
echo "every tile equals mkmip's of that tile alone: $same"
clean
