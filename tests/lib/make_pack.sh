#!/usr/bin/env bash
# tests/lib/make_pack.sh URL DIR - upload the test asset pack to the server
# at URL and print its id (the web page's, the viewer's and the benchmark's
# pack tests draw it beside render.png). Everything is made here (files in
# DIR): ASSET_TOOL (build/tests/asset_tool) writes the textures, the models
# are written by hand below.
#   textures.moss       a mottled 256 x 256 JPEG
#   textures.bark       pure red, PNG
#   textures.leaf_bush  leaves on transparency (alpha mask), PNG
#   models.tree         a square trunk of quads with caps and usemtl, Z up
#   models.shrub        a cross of two quads, written Y up ("up": "y"), x 1.5
# Optional env: MAKE_PACK_TEXTURE (side of the moss JPEG, 256),
# MAKE_PACK_SEED (its pattern, 1: another seed makes new files, a new pack).
set -euo pipefail
URL=${1:?url}
DIR=${2:?dir}
: "${ASSET_TOOL:?set ASSET_TOOL to build/tests/asset_tool}"
SIDE=${MAKE_PACK_TEXTURE:-256}
SEED=${MAKE_PACK_SEED:-1}
mkdir -p "$DIR"
"$ASSET_TOOL" jpeg "$SIDE" "$SIDE" "$SEED" "$DIR/moss.jpg"
"$ASSET_TOOL" png 64 64 255 0 0 255 "$DIR/bark.png"
"$ASSET_TOOL" leaf 256 256 "$DIR/leaf.png"
cat > "$DIR/tree.obj" <<'EOF'
# hand-written trunk: four sides and a top, quads, Z up
mtllib tree.mtl
o Trunk
v -0.3 -0.3 -0.4
v 0.3 -0.3 -0.4
v 0.3 0.3 -0.4
v -0.3 0.3 -0.4
v -0.12 -0.12 6.5
v 0.12 -0.12 6.5
v 0.12 0.12 6.5
v -0.12 0.12 6.5
vt 0 0
vt 1 0
vt 1 8
vt 0 8
usemtl Bark
s 1
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
f 3/1 4/2 8/3 7/4
f 4/1 1/2 5/3 8/4
usemtl Cut
s off
f 5/1 6/2 7/3 8/4
EOF
cat > "$DIR/shrub.obj" <<'EOF'
# hand-written shrub: two crossed quads, Y up (Blender's axes), 0.2 x 0.14
o Shrub
v -0.1 0 0
v 0.1 0 0
v 0.1 0.14 0
v -0.1 0.14 0
v 0 0 -0.1
v 0 0 0.1
v 0 0.14 0.1
v 0 0.14 -0.1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0.6 1
vn 1 0.6 0
usemtl Leaves
f 1/1/1 2/2/1 3/3/1 4/4/1
f 5/1/2 6/2/2 7/3/2 8/4/2
EOF
up() {
    local out
    out=$(curl -sS --data-binary @"$1" -H "Content-Type: $2" "$URL/v1/assets/files")
    local id
    id=$(printf '%s' "$out" | sed -n 's/^{"id":"\([0-9a-f]\{64\}\)".*/\1/p')
    [ -n "$id" ] || { echo "make_pack.sh: upload of $1: $out" >&2; exit 1; }
    printf '%s' "$id"
}
MOSS=$(up "$DIR/moss.jpg" image/jpeg)
BARK=$(up "$DIR/bark.png" image/png)
LEAF=$(up "$DIR/leaf.png" image/png)
TREE=$(up "$DIR/tree.obj" model/obj)
SHRUB=$(up "$DIR/shrub.obj" model/obj)
PACK='{"textures":{"moss":"'$MOSS'","bark":"'$BARK'","leaf_bush":"'$LEAF'"},
       "models":{"tree":{"file":"'$TREE'"},"shrub":{"file":"'$SHRUB'","up":"y","scale":1.5}}}'
out=$(curl -sS --data-binary "$PACK" "$URL/v1/assets/packs")
id=$(printf '%s' "$out" | sed -n 's/^{"id":"\([0-9a-f]\{64\}\)".*/\1/p')
[ -n "$id" ] || { echo "make_pack.sh: pack: $out" >&2; exit 1; }
printf '%s' "$out" > "$DIR/pack-answer.json"
echo "$id"
