#!/bin/sh
# `understory recipe`: the documented default, --doc, --check, --canonical.
. "$(dirname "$0")/lib.sh"

expect_exit 0 "recipe" "$BIN" recipe
cp "$TMP/out" "$TMP/default.json"
grep -q '"\$comment"' "$TMP/default.json" && pass || fail "default recipe has no \$comment"
python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$TMP/default.json" && pass \
    || fail "default recipe is not JSON"
expect_exit 0 "check default" "$BIN" recipe --check "$TMP/default.json"
id=$(cat "$TMP/out")
[ ${#id} -eq 64 ] && pass || fail "id '$id'"
printf '{}' >"$TMP/empty.json"
expect_exit 0 "check {}" "$BIN" recipe --check "$TMP/empty.json"
[ "$(cat "$TMP/out")" = "$id" ] && pass || fail "{} and the documented default differ in id"
expect_exit 0 "canonical" "$BIN" recipe --canonical "$TMP/empty.json"
grep -q '^{"version":1,"extent":\[15, 15\]' "$TMP/out" && pass || fail "canonical JSON"
[ "$(tr -d '\n' <"$TMP/out" | sha256sum | cut -d' ' -f1)" = "$id" ] && pass \
    || fail "id is not the SHA-256 of the canonical JSON"

expect_exit 0 "doc" "$BIN" recipe --doc
python3 - "$TMP/out" "$SRC/docs/recipe.md" <<'PY' && pass || fail "docs/recipe.md lacks the table of recipe --doc"
import sys
assert open(sys.argv[1]).read() in open(sys.argv[2]).read()
PY

printf '{"foliage":{"bush":{"colour":1}}}' >"$TMP/bad.json"
expect_exit 1 "check bad" "$BIN" recipe --check "$TMP/bad.json"
expect_err "foliage.bush.colour: unknown key" "check bad"
expect_exit 1 "check missing" "$BIN" recipe --check "$TMP/missing.json"
head -c 70000 /dev/zero | tr '\0' ' ' >"$TMP/big.json"
expect_exit 1 "check big" "$BIN" recipe --check "$TMP/big.json"
expect_err "the limit is 65536 bytes" "check big"
expect_exit 2 "bad option" "$BIN" recipe --bogus
expect_err "usage: understory recipe" "bad option"
expect_exit 2 "check without file" "$BIN" recipe --check
finish
