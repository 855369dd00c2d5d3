#!/bin/sh
# `understory generate`: argument checking, outputs and their bytes.
. "$(dirname "$0")/lib.sh"

# ---- bad arguments: usage on stderr, exit 2
expect_exit 2 "no arguments" "$BIN" generate
expect_err "usage: understory generate" "no arguments"
expect_exit 2 "no --out" "$BIN" generate --seed 1
expect_err "--out is required" "no --out"
expect_exit 2 "no --seed" "$BIN" generate --out "$TMP/x"
for bad in -1 +1 1x x1 "" " 1" 0x10 1.0 4294967296 99999999999999999999 1e3; do
    expect_exit 2 "--seed '$bad'" "$BIN" generate --seed "$bad" --out "$TMP/x"
    expect_err "--seed: expected a decimal integer in [0, 4294967295]" "--seed '$bad'"
done
expect_exit 2 "unknown option" "$BIN" generate --seed 1 --out "$TMP/x" --colour red
expect_err "unknown argument '--colour'" "unknown option"
expect_exit 2 "missing value" "$BIN" generate --seed 1 --out
expect_exit 2 "repeated option" "$BIN" generate --seed 1 --seed 2 --out "$TMP/x"
for bad in 0 65 -2 two; do
    expect_exit 2 "--threads $bad" "$BIN" generate --seed 1 --out "$TMP/x" --threads "$bad"
done
[ ! -e "$TMP/x" ] && pass || fail "a usage error created the output directory"
expect_exit 0 "--help" "$BIN" generate --help
grep -q "usage: understory generate" "$TMP/out" && pass || fail "--help prints usage on stdout"

# ---- runtime failures: exit 1 with the file named
expect_exit 1 "missing map" "$BIN" generate --seed 1 --out "$TMP/x" --map "$TMP/nope.png"
expect_err "$TMP/nope.png" "missing map"
printf 'not a png at all' >"$TMP/text.png"
expect_exit 1 "text map" "$BIN" generate --seed 1 --out "$TMP/x" --map "$TMP/text.png"
expect_err "not a PNG" "text map"
head -c 1000 "$SRC/assets/default-map.png" >"$TMP/cut.png"
expect_exit 1 "truncated map" "$BIN" generate --seed 1 --out "$TMP/x" --map "$TMP/cut.png"
expect_err "truncated" "truncated map"
printf '{"foliage":{"tree":{"limit":-3}}}' >"$TMP/bad.json"
expect_exit 1 "bad recipe" "$BIN" generate --seed 1 --out "$TMP/x" --recipe "$TMP/bad.json"
expect_err "foliage.tree.limit: expected an integer in [0, 200000], got -3" "bad recipe"
: >"$TMP/file"
expect_exit 1 "out is a file" "$BIN" generate --seed 1 --out "$TMP/file"

# ---- a scene with the defaults
OUT=$TMP/s13
expect_exit 0 "generate seed 13" "$BIN" generate --seed 13 --out "$OUT"
for f in manifest.json height.f32 variant.f32 leaf_layer.f32 height.png \
         instances/sapling.bin instances/bush.bin instances/shrub.bin instances/tree.bin; do
    [ -f "$OUT/$f" ] && pass || fail "missing $f"
done
[ -z "$(find "$OUT" -name ".*.tmp.*")" ] && [ "$(find "$OUT" -type f | wc -l)" -eq 9 ] && pass || fail "temporary or extra files left"
# The files are the library's blobs: digests equal unit.test_serialize's goldens
# (seed 13, default map).
GOLD=$SRC/tests/unit/test_serialize_golden.h
i=0
for f in height.f32 variant.f32 leaf_layer.f32 height.png instances/sapling.bin \
         instances/bush.bin instances/shrub.bin instances/tree.bin manifest.json; do
    i=$((i + 1))
    want=$(awk '/\{13u, 1, \{/{on=1; next} on && /"/{n++; gsub(/[ ",]/,""); if (n=='$i') {print; exit}}' "$GOLD")
    got=$(sha256sum "$OUT/$f" | cut -d' ' -f1)
    [ -n "$want" ] && [ "$got" = "$want" ] && pass || fail "$f digest $got, golden $want"
done
# Sizes agree with the manifest.
python3 - "$OUT" <<'PY' && pass || fail "manifest does not describe the files"
import json, os, sys
d = sys.argv[1]
m = json.load(open(os.path.join(d, "manifest.json")))
assert list(m) == ["generator", "seed", "map", "recipe", "extent", "grids", "height_png",
                   "foliage", "camera", "sky"], list(m)
assert m["seed"] == 13 and m["map"] == "default" and m["recipe"] == "default"
assert m["generator"].startswith("understory-gen/")
for name, g in m["grids"].items():
    assert g["format"] == "float32le"
    assert g["bytes"] == g["width"] * g["height"] * 4 == os.path.getsize(os.path.join(d, g["url"])), name
assert [f["kind"] for f in m["foliage"]] == ["sapling", "bush", "shrub", "tree"]
for f in m["foliage"]:
    assert f["stride"] == 64
    assert os.path.getsize(os.path.join(d, f["url"])) == f["count"] * 64, f["kind"]
assert 0 < m["foliage"][3]["count"] <= 60
png = open(os.path.join(d, m["height_png"]["url"]), "rb").read()
assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[24] == 16 and png[25] == 0
PY

# Threads do not change anything; the same inputs give the same bytes.
expect_exit 0 "generate seed 13, 2 threads" "$BIN" generate --seed 13 --out "$TMP/s13b" --threads 2
diff -r "$OUT" "$TMP/s13b" >/dev/null && pass || fail "--threads 2 changed the output"
# Regenerating over an existing directory replaces the files.
expect_exit 0 "regenerate" "$BIN" generate --seed 13 --out "$OUT"
diff -r "$OUT" "$TMP/s13b" >/dev/null && pass || fail "regenerating changed the output"

# An explicit map: same pixels as the default -> same blobs, map id = SHA-256 of the file.
expect_exit 0 "explicit map" "$BIN" generate --seed 13 --out "$TMP/m" --map "$SRC/assets/default-map.png"
id=$(sha256sum "$SRC/assets/default-map.png" | cut -d' ' -f1)
grep -q "\"map\":	\"$id\"" "$TMP/m/manifest.json" && pass || fail "map id is not the file's SHA-256"
cmp -s "$TMP/m/height.f32" "$OUT/height.f32" && cmp -s "$TMP/m/instances/tree.bin" "$OUT/instances/tree.bin" \
    && pass || fail "same map pixels gave different blobs"

# A recipe file: recipe id = `understory recipe --check`; only the trees change.
printf '{"foliage": {"tree": {"limit": 20}}}\n' >"$TMP/r.json"
expect_exit 0 "with recipe" "$BIN" generate --seed 13 --out "$TMP/r" --recipe "$TMP/r.json"
rid=$("$BIN" recipe --check "$TMP/r.json")
[ ${#rid} -eq 64 ] && grep -q "\"recipe\":	\"$rid\"" "$TMP/r/manifest.json" && pass \
    || fail "recipe id '$rid' not in the manifest"
[ "$(wc -c <"$TMP/r/instances/tree.bin")" -le 1280 ] && pass || fail "tree limit ignored"
cmp -s "$TMP/r/instances/bush.bin" "$OUT/instances/bush.bin" && pass \
    || fail "changing the trees changed the bushes"

# Another seed differs.
expect_exit 0 "seed 4294967295" "$BIN" generate --seed 4294967295 --out "$TMP/max"
grep -q '"seed":	4294967295,' "$TMP/max/manifest.json" && pass || fail "seed 4294967295 in manifest"
cmp -s "$TMP/max/height.f32" "$OUT/height.f32" && fail "seed does not change the height" || pass

finish
