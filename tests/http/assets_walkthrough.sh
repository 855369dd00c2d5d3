#!/usr/bin/env bash
# docs/assets.md, "Make your own pack": every ```sh block of that section
# run as written (only the server URL is this test's), in a directory
# holding the files it names, made here: bark.jpg (asset_tool), leaves.png
# (asset_tool), trunk.obj (a Y-up trunk of quads, as Blender writes it).
# understory-viewer, the one command that needs a window, is a function
# that records its arguments (the viewer tier runs --assets for real).
# Then: each step did what the text says (ids, the pack's answer without
# warnings, the pictures with and without the pack differ, the prepared
# model, the stored pack). Skips (77) when no render backend starts.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"
: "${ASSET_TOOL:?set ASSET_TOOL to build/tests/asset_tool}"
start_server --threads 2 --render-threads 1 || exit 1
wait_readyz 120 || { fail "readyz"; finish; exit 1; }
req GET /readyz
if [ "$(json 'j["render"]["available"]')" != true ]; then
    echo "no render backend here: the walk-through renders"
    stop_server
    exit 77
fi

W="$TEST_TMP/walk"
mkdir -p "$W"
"$ASSET_TOOL" jpeg 512 512 9 "$W/bark.jpg"
"$ASSET_TOOL" leaf 256 256 "$W/leaves.png"
cat > "$W/trunk.obj" <<'EOF'
# Blender 4.1.1 OBJ File: 'trunk.blend'
mtllib trunk.mtl
o Trunk
v -0.3 -0.4 0.3
v 0.3 -0.4 0.3
v 0.3 -0.4 -0.3
v -0.3 -0.4 -0.3
v -0.1 6.5 0.1
v 0.1 6.5 0.1
v 0.1 6.5 -0.1
v -0.1 6.5 -0.1
vt 0 0
vt 1 0
vt 1 8
vt 0 8
s 1
usemtl Bark
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
f 3/1 4/2 8/3 7/4
f 4/1 1/2 5/3 8/4
f 5/1 6/2 7/3 8/4
EOF

python3 - "$SRC/docs/assets.md" "$URL" "$W/walk.sh" <<'PY'
import re, sys
doc, url, out = sys.argv[1:4]
text = open(doc).read()
m = re.search(r"^### Make your own pack\n(.*?)^### ", text, re.S | re.M)
if not m:
    sys.exit("docs/assets.md has no section 'Make your own pack'")
blocks = re.findall(r"^```sh\n(.*?)^```", m.group(1), re.S | re.M)
if len(blocks) < 4:
    sys.exit("expected at least 4 sh blocks, found %d" % len(blocks))
script = "\n".join(blocks)
if script.count("S=http://localhost:8080\n") != 1:
    sys.exit("the walk-through does not set S=http://localhost:8080 once")
script = script.replace("S=http://localhost:8080\n", "S=%s\n" % url)
with open(out, "w") as f:
    f.write("set -euo pipefail\n")
    f.write("understory-viewer() { printf '%s\\n' \"$*\" > viewer.args; }\n")
    f.write(script)
    f.write("\ndeclare -p BARK LEAVES TRUNK PACK > vars.sh\n")
print("%d blocks, %d lines" % (len(blocks), script.count("\n")))
PY
check "the walk-through's blocks extracted" [ -s "$W/walk.sh" ]
( cd "$W" && bash walk.sh > walk.out 2>&1 )
RC=$?
echo "--- the walk-through's output"
cat "$W/walk.out"
check "the walk-through runs to its end (exit $RC)" [ "$RC" = 0 ]
. "$W/vars.sh" 2>/dev/null || true
idok() { [[ "$1" =~ ^[0-9a-f]{64}$ ]]; }
for v in BARK LEAVES TRUNK PACK; do
    check "$v is an id" idok "${!v:-}"
done
check "step 1 shows the JPEG's answer" grep -q '"content_type":"image/jpeg","bytes":[0-9]*,"width":512,"height":512' "$W/walk.out"
check "bark id = SHA-256 of bark.jpg" [ "${BARK:-}" = "$(sha256sum "$W/bark.jpg" | cut -c1-64)" ]
check "step 2 shows the pack's answer, without warnings" grep -q '"warnings":\[\]}' "$W/walk.out"
check "the pack names the trunk turned Z up" grep -q "\"tree\":{\"file\":\"${TRUNK:-x}\",\"up\":\"y\",\"scale\":1}" "$W/walk.out"
check "mine.png is a PNG" [ "$(head -c 4 "$W/mine.png" | od -An -tx1 | tr -d ' ')" = 89504e47 ]
check "builtin.png is a PNG" [ "$(head -c 4 "$W/builtin.png" | od -An -tx1 | tr -d ' ')" = 89504e47 ]
differ() { ! cmp -s "$1" "$2"; }
check "the pack changed the picture" differ "$W/mine.png" "$W/builtin.png"
check "the page's link" grep -qx "$URL/?seed=13&assets=${PACK:-x}" "$W/walk.out"
check "the viewer named with the pack" grep -qx -- "--server $URL --seed 13 --assets ${PACK:-x}" "$W/viewer.args"
check "step 4: the prepared model" grep -q "^# Understory: models.tree of pack ${PACK:-x}" "$W/walk.out"
req GET "/v1/assets/packs/${PACK:-x}"
check "step 4: the stored pack printed" grep -qF "$(cat "$BODY")" "$W/walk.out"
stop_server
finish
