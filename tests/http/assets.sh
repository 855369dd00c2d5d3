#!/usr/bin/env bash
# Asset packs through the real server (no rendering: assets_render.sh draws
# them): textures and models uploaded (201/200, ids, what the check found),
# read back byte for byte; every refusal a JSON error with its status (415
# type, 422 bad file, 413 too large, 400 empty, 401 token, 507 quota); packs
# (canonical form and id, the files checked against their slots, errors
# naming the slot, model warnings in the answer), the prepared model; lists;
# persistence across a restart; kill -9 in the middle of an upload (no
# partial file); the shared cache of decoded files bounded by bytes and
# dropping a pack used once after --asset-idle-s.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"
: "${ASSET_TOOL:?set ASSET_TOOL to build/tests/asset_tool}"
COMMON="--render-backend none --threads 2"
T=$TEST_TMP
sha() { sha256sum "$1" | cut -c1-64; }
metric() { curl -s "$URL/metrics" | sed -n "s/^$1 //p"; }

# ---- the files a user brings: made here
"$ASSET_TOOL" png 64 64 255 0 0 255 "$T/red.png"
"$ASSET_TOOL" png 32 32 0 0 255 255 "$T/blue.png"
"$ASSET_TOOL" png 64 64 40 120 40 255 "$T/opaque.png"
"$ASSET_TOOL" leaf 128 128 "$T/leaf.png"
"$ASSET_TOOL" jpeg 96 64 3 "$T/moss.jpg"
"$ASSET_TOOL" png 4097 1 1 2 3 255 "$T/wide.png"
head -c 300 "$T/moss.jpg" > "$T/cut.jpg"
# A trunk as Blender exports it: Y up, quads, materials, groups, smoothing,
# a negative index; 5 polygons (4 sides, a top), 10 triangles.
cat > "$T/trunk.obj" <<'EOF'
# Blender 4.1.1 OBJ File: 'trunk.blend'
mtllib trunk.mtl
o Trunk
v -0.25 -0.3 0.25
v 0.25 -0.3 0.25
v 0.25 -0.3 -0.25
v -0.25 -0.3 -0.25
v -0.15 6 0.15
v 0.15 6 0.15
v 0.15 6 -0.15
v -0.15 6 -0.15
vt 0 0
vt 1 0
vt 1 7.5
vt 0 7.5
s 1
g bark
usemtl Bark
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
f 3/1 4/2 8/3 7/4
f 4/1 1/2 5/3 8/4
usemtl Cut
s off
f -4/1 -3/2 -2/3 -1/4
EOF
printf 'v 0 0 0\nv 1 0 0\nf 1 2 3\n' > "$T/badindex.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvp 0.5\nf 1 2 3\n' > "$T/vp.obj"
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n' > "$T/flat.obj"
# half of its triangles degenerate (a repeated corner)
printf 'v 0 0 0\nv 0.1 0 0\nv 0 0.1 0.3\nv 0.1 0.1 0.3\nf 1 2 3\nf 2 4 3\nf 1 1 2\nf 3 3 4\n' > "$T/degen.obj"

SERVER_DATA="$T/data"
mkdir -p "$SERVER_DATA/assets/files" "$SERVER_DATA/assets/packs"
printf 'partial' > "$SERVER_DATA/assets/files/.tmp.0123.1.1"   # what a crash leaves
printf '{"tex' > "$SERVER_DATA/assets/packs/.tmp.4567.1.1"
start_server $COMMON || exit 1
check "stale temporary asset file removed at start" [ ! -e "$SERVER_DATA/assets/files/.tmp.0123.1.1" ]
check "stale temporary pack removed at start" [ ! -e "$SERVER_DATA/assets/packs/.tmp.4567.1.1" ]

# ---- files
post_file() { req POST /v1/assets/files --data-binary @"$1" -H "Content-Type: $2"; }
post_file "$T/red.png" image/png
expect_code 201 "PNG upload"
RED=$(json 'j["id"]')
check "file id = SHA-256 of the bytes" [ "$RED" = "$(sha "$T/red.png")" ]
expect_header Location "^/v1/assets/files/$RED\$" "Location of the upload"
check "PNG answer: size and type" [ "$(json '(j["width"], j["height"], j["content_type"], j["transparent"], j["bytes"])')" = "(64, 64, 'image/png', 0, $(stat -c %s "$T/red.png"))" ]
post_file "$T/red.png" "image/PNG; charset=binary"
expect_code 200 "the same PNG again: 200 (content type case and parameters ignored)"
check "same id the second time" [ "$(json 'j["id"]')" = "$RED" ]
post_file "$T/blue.png" image/png; expect_code 201 "second PNG"; BLUE=$(json 'j["id"]')
post_file "$T/opaque.png" image/png; expect_code 201 "opaque PNG"; OPAQUE=$(json 'j["id"]')
post_file "$T/leaf.png" image/png; expect_code 201 "leaf PNG"; LEAF=$(json 'j["id"]')
check "leaf PNG: share of transparent texels" python3 -c "import sys; sys.exit(not 0.2 < $(json 'j["transparent"]') < 0.9)"
post_file "$T/moss.jpg" image/jpeg
expect_code 201 "JPEG upload"
MOSS=$(json 'j["id"]')
check "JPEG answer" [ "$(json '(j["width"], j["height"], j["content_type"])')" = "(96, 64, 'image/jpeg')" ]
post_file "$T/trunk.obj" model/obj
expect_code 201 "OBJ upload (quads, usemtl, mtllib, o, g, s, negative indices)"
TRUNK=$(json 'j["id"]')
check "OBJ answer: 5 polygons triangulated into 10 triangles, none degenerate" \
    [ "$(json '(j["polygons"], j["triangles"], j["degenerate"], j["content_type"])')" = "(5, 10, 0, 'model/obj')" ]
check "OBJ answer: bounds as written" [ "$(json '(j["bounds"]["min"], j["bounds"]["max"])')" = "([-0.25, -0.3, -0.25], [0.25, 6, 0.25])" ]
post_file "$T/degen.obj" model/obj
expect_code 201 "OBJ with degenerate triangles"
DEGEN=$(json 'j["id"]')
check "degenerate triangles counted" [ "$(json '(j["triangles"], j["degenerate"])')" = "(2, 2)" ]

req GET "/v1/assets/files/$RED"
expect_code 200 "GET a PNG back"
check "same bytes back (PNG)" cmp -s "$BODY" "$T/red.png"
expect_header Content-Type '^image/png$' "PNG content type, told by its bytes"
expect_header Cache-Control immutable "asset files are immutable"
ETAG=$(header ETag)
req GET "/v1/assets/files/$RED" -H "If-None-Match: $ETAG"
expect_code 304 "If-None-Match"
req GET "/v1/assets/files/$MOSS"
check "same bytes back (JPEG)" cmp -s "$BODY" "$T/moss.jpg"
expect_header Content-Type '^image/jpeg$' "JPEG content type"
req GET "/v1/assets/files/$TRUNK" -H 'Accept-Encoding: gzip' --compressed
check "same bytes back (OBJ)" cmp -s "$BODY" "$T/trunk.obj"
expect_header Content-Type '^model/obj$' "OBJ content type"
head_req "/v1/assets/files/$TRUNK"
expect_code 200 "HEAD of a file"
req GET /v1/assets/files
check "list of files" [ "$(json '(j["count"], sorted(o["id"] for o in j["files"]) == sorted(["'$RED'","'$BLUE'","'$OPAQUE'","'$LEAF'","'$MOSS'","'$TRUNK'","'$DEGEN'"]))')" = "(7, True)" ]
req OPTIONS /v1/assets/files -H 'Origin: http://example.com' -H 'Access-Control-Request-Method: POST'
expect_code 204 "CORS preflight of the upload"
expect_header Access-Control-Allow-Methods POST "preflight allows POST"

# refusals
req POST /v1/assets/files -H 'Content-Type: image/png' --data-binary ''
expect_error 400 "empty file"
req POST /v1/assets/files --data-binary @"$T/red.png" -H 'Content-Type:'
expect_error 415 "no Content-Type"
post_file "$T/trunk.obj" text/plain; expect_error 415 "text/plain"
check "415 lists the accepted types" grep -q 'model/obj' "$BODY"
post_file "$T/red.png" image/jpeg; expect_error 415 "a PNG declared as JPEG"
check "415 says what the bytes are" grep -q 'is a PNG image' "$BODY"
post_file "$T/moss.jpg" model/obj; expect_error 415 "a JPEG declared as OBJ"
post_file "$T/trunk.obj" image/png; expect_error 415 "an OBJ declared as PNG"
post_file "$T/cut.jpg" image/jpeg; expect_error 422 "a truncated JPEG"
check "422 code bad_asset" [ "$(json 'j["error"]["code"]')" = bad_asset ]
check "the reason: truncated" grep -qi 'truncat\|premature' "$BODY"
post_file "$T/wide.png" image/png; expect_error 422 "a PNG 4097 px wide"
check "the reason names the 4096 limit" grep -q 4096 "$BODY"
post_file "$T/badindex.obj" model/obj; expect_error 422 "an OBJ index out of range"
check "the reason names the line" grep -q 'line 3' "$BODY"
post_file "$T/vp.obj" model/obj; expect_error 422 "an OBJ statement not in the grammar"
post_file "$T/flat.obj" model/obj; expect_error 422 "an OBJ with only degenerate faces"
head -c $((17 * 1024 * 1024)) /dev/zero > "$T/big.bin"
UP=$(curl -s -o "$BODY" -D "$HDRS" -w '%{http_code} %{size_upload}' -H 'Content-Type: image/png' \
     --data-binary @"$T/big.bin" "$URL/v1/assets/files")
CODE=${UP% *}
expect_error 413 "17 MiB asset file"
check "413 before the body was sent" [ "${UP#* }" -lt 1048576 ]
rm -f "$T/big.bin"
req GET "/v1/assets/files/$(printf 'f%.0s' $(seq 64))"
expect_error 404 "unknown file id"
req GET /v1/assets/files/nothex
expect_error 404 "malformed file id"

# ---- packs
post_pack() { req POST /v1/assets/packs --data-binary "$1"; }
post_pack '{"textures": {"bark": "'$RED'", "moss": "'$MOSS'", "leaf_bush": "'$LEAF'"},
            "models": {"tree": {"file": "'$TRUNK'", "up": "y"}}}'
expect_code 201 "pack upload"
PACK=$(json 'j["id"]')
expect_header Location "^/v1/assets/packs/$PACK\$" "Location of the pack"
CANON='{"textures":{"moss":"'$MOSS'","bark":"'$RED'","leaf_bush":"'$LEAF'"},"models":{"tree":{"file":"'$TRUNK'","up":"y","scale":1}}}'
check "pack id = SHA-256 of the canonical form" [ "$PACK" = "$(printf '%s' "$CANON" | sha256sum | cut -c1-64)" ]
check "the answer carries the canonical pack" [ "$(json 'json.dumps(j["pack"], separators=(",", ":"))')" = "$CANON" ]
check "per slot what was found" [ "$(json '(j["textures"]["moss"]["format"], j["textures"]["moss"]["width"], j["textures"]["bark"]["format"], j["models"]["tree"]["triangles"])')" = "('jpeg', 96, 'png', 10)" ]
check "the model's bounds after up y: Z up" [ "$(json '(j["models"]["tree"]["bounds"]["min"], j["models"]["tree"]["bounds"]["max"])')" = "([-0.25, -0.25, -0.3], [0.25, 0.25, 6])" ]
check "no warnings for a fitting trunk" [ "$(json 'j["warnings"]')" = "[]" ]
post_pack '{ "models" : {"tree": {"up": "y", "scale": 1.0, "file": "'$TRUNK'"}},
             "textures": {"leaf_bush": "'$LEAF'", "bark": "'$RED'", "moss": "'$MOSS'"} }'
expect_code 200 "the same pack written differently: 200"
check "same id" [ "$(json 'j["id"]')" = "$PACK" ]
req GET "/v1/assets/packs/$PACK"
expect_code 200 "GET the pack"
check "GET gives the canonical form" [ "$(cat "$BODY")" = "$CANON" ]
expect_header Content-Type '^application/json' "pack content type"
# warnings
post_pack '{"models": {"tree": {"file": "'$TRUNK'"}}}'
expect_code 201 "a Y-up model without up y is stored"
check "with a warning to try up y" [ "$(json '[w["slot"] for w in j["warnings"] if "up" in w["message"] and "\"y\"" in w["message"]]')" = "['models.tree']" ]
post_pack '{"models": {"tree": {"file": "'$TRUNK'", "up": "y", "scale": 100}}}'
expect_code 201 "a model 100 times too large is stored"
check "with a size warning" grep -q 'check \\"scale\\"' "$BODY"
post_pack '{"models": {"bush": {"file": "'$DEGEN'"}}}'
expect_code 201 "a model with degenerate triangles"
check "warning: 2 degenerate triangles dropped" grep -q '2 degenerate triangles' "$BODY"
# the prepared model
req GET "/v1/assets/packs/$PACK/models/tree.obj"
expect_code 200 "the prepared model"
expect_header Content-Type '^model/obj$' "prepared model type"
check "prepared model: 10 triangles, Z up" python3 - "$BODY" <<'PY'
import sys
v, f = [], 0
for line in open(sys.argv[1]):
    p = line.split()
    if p and p[0] == "v": v.append([float(x) for x in p[1:4]])
    if p and p[0] == "f":
        f += 1
        assert all(len(set(c.split("/"))) == 1 for c in p[1:4]), line
zs = [x[2] for x in v]
sys.exit(not (f == 10 and abs(min(zs) + 0.3) < 1e-6 and max(zs) == 6.0))
PY
req GET "/v1/assets/packs/$PACK/models/sapling.obj"
expect_error 404 "a model slot the pack does not name"
req GET "/v1/assets/packs/$PACK/models/oak.obj"
expect_error 404 "no such model slot"
# refusals
post_pack ''; expect_error 400 "empty pack"
post_pack '{"textures": '; expect_error 422 "pack that is not JSON"
check "code invalid_pack" [ "$(json 'j["error"]["code"]')" = invalid_pack ]
post_pack '{"textures": {"mos": "'$RED'"}}'; expect_error 422 "unknown texture slot"
check "the message names the field and the slots" grep -q 'textures.mos: unknown texture slot (the slots: moss' "$BODY"
post_pack '{"models": {"tree": {"file": "'$TRUNK'", "scale": 0}}}'; expect_error 422 "scale 0"
check "the message names models.tree.scale" grep -q 'models.tree.scale' "$BODY"
post_pack '{"textures": {"bark": "'$(printf '0%.0s' $(seq 64))'"}}'
expect_code 422 "a file that is not stored"
check "missing_file naming the slot" [ "$(json '(j["error"]["code"], j["error"]["slot"], j["error"]["status"])')" = "('missing_file', 'textures.bark', 422)" ]
post_pack '{"textures": {"leaf_shrub": "'$MOSS'"}}'
expect_code 422 "a JPEG in a leaf slot"
check "bad_asset naming the slot, saying why" [ "$(json '(j["error"]["code"], j["error"]["slot"], "alpha" in j["error"]["message"])')" = "('bad_asset', 'textures.leaf_shrub', True)" ]
post_pack '{"textures": {"leaf_bush": "'$OPAQUE'"}}'
expect_code 422 "an opaque PNG in a leaf slot"
check "the alpha mask rule" grep -q 'transparent' "$BODY"
post_pack '{"textures": {"bark": "'$TRUNK'"}}'
expect_code 422 "a model in a texture slot"
post_pack '{"models": {"shrub": {"file": "'$RED'"}}}'
expect_code 422 "an image in a model slot"
check "naming models.shrub" [ "$(json 'j["error"]["slot"]')" = models.shrub ]
python3 -c "print('{\"textures\": {' + ' '*17000 + '}}')" > "$T/big.json"
req POST /v1/assets/packs --data-binary @"$T/big.json"; expect_error 413 "pack over 16 KiB"
req GET "/v1/assets/packs/$(printf 'a%.0s' $(seq 64))"; expect_error 404 "unknown pack"
req GET /v1/assets/packs
check "list of packs" [ "$(json '(j["count"], "'$PACK'" in [o["id"] for o in j["packs"]])')" = "(4, True)" ]
req GET /metrics
check "metrics: stored files and packs" [ "$(sed -n 's/^understory_stored_asset_files //p;s/^understory_stored_packs //p' "$BODY" | tr '\n' ' ')" = "7 4 " ]
expect_healthy "after the refusals"

# ---- persistence across a restart
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
check "files on disk by id" [ -f "$SERVER_DATA/assets/files/$TRUNK" -a -f "$SERVER_DATA/assets/packs/$PACK.json" ]
start_server $COMMON || exit 1
req GET "/v1/assets/files/$MOSS"
check "JPEG after the restart" cmp -s "$BODY" "$T/moss.jpg"
req GET "/v1/assets/packs/$PACK"
check "pack after the restart" [ "$(cat "$BODY")" = "$CANON" ]
post_pack "$CANON"; expect_code 200 "pack upload after the restart: 200"

# ---- kill -9 in the middle of an upload
python3 - "$T/noise.obj" <<'PY'
import random, sys
random.seed(7)
with open(sys.argv[1], "w") as f:   # ~1.5 MB of OBJ
    for i in range(30000):
        f.write("v %.6f %.6f %.6f\n" % (random.random(), random.random(), random.random()))
    for i in range(1, 29998, 3):
        f.write("f %d %d %d\n" % (i, i + 1, i + 2))
PY
NID=$(sha "$T/noise.obj")
curl -s -o /dev/null --limit-rate 300K -H 'Content-Type: model/obj' --data-binary @"$T/noise.obj" \
    "$URL/v1/assets/files" &
CURL_PID=$!
sleep 1.5
kill_server
wait "$CURL_PID" 2>/dev/null
check "no partial file under its id" [ ! -e "$SERVER_DATA/assets/files/$NID" ]
start_server $COMMON || exit 1
check "no temporary file after the restart" [ -z "$(find "$SERVER_DATA" -name '.tmp.*')" ]
req GET "/v1/assets/files/$NID"; expect_error 404 "the interrupted upload is absent"
req GET /v1/assets/files
check "the list has only the acknowledged files" [ "$(json 'j["count"]')" = 7 ]
post_file "$T/noise.obj" model/obj; expect_code 201 "the whole upload after the crash"
req GET "/v1/assets/files/$NID"
check "stored whole" cmp -s "$BODY" "$T/noise.obj"
stop_server

# ---- quotas and the token
SERVER_DATA="$T/quota"
start_server $COMMON --max-asset-files 2 --max-packs 1 || exit 1
post_file "$T/red.png" image/png; expect_code 201 "quota: file 1"
post_file "$T/blue.png" image/png; expect_code 201 "quota: file 2"
post_file "$T/opaque.png" image/png; expect_error 507 "quota: file 3 of 2"
check "507 quota_exceeded" [ "$(json 'j["error"]["code"]')" = quota_exceeded ]
post_pack '{"textures": {"bark": "'$RED'"}}'; expect_code 201 "quota: pack 1"
post_pack '{"textures": {"bark": "'$BLUE'"}}'; expect_error 507 "quota: pack 2 of 1"
check "no third file stored" [ "$(ls "$SERVER_DATA/assets/files" | wc -l)" = 2 ]
stop_server
SERVER_DATA="$T/quota-bytes"
start_server $COMMON --max-asset-bytes 1000 || exit 1
post_file "$T/red.png" image/png; expect_code 201 "byte quota: a small file"
post_file "$T/moss.jpg" image/jpeg; expect_error 507 "byte quota exceeded"
stop_server
SERVER_DATA="$T/token"
start_server $COMMON --token s3cret || exit 1
post_file "$T/red.png" image/png; expect_error 401 "file upload without the token"
post_pack '{}'; expect_error 401 "pack upload without the token"
req POST /v1/assets/files --data-binary @"$T/red.png" -H 'Content-Type: image/png' -H 'Authorization: Bearer s3cret'
expect_code 201 "file upload with the token"
req POST /v1/assets/packs --data-binary '{}' -H 'Authorization: Bearer s3cret'
expect_code 201 "the empty pack with the token"
check "the empty pack's canonical form" [ "$(json 'json.dumps(j["pack"], separators=(",", ":"))')" = '{"textures":{},"models":{}}' ]
req GET "/v1/assets/files/$RED"; expect_code 200 "GETs need no token"
stop_server

# ---- the shared cache: bounded by bytes, and a pack used once goes
SERVER_DATA="$T/cache"
start_server $COMMON --asset-cache-mb 1 --asset-idle-s 1 || exit 1
"$ASSET_TOOL" png 512 512 10 20 30 255 "$T/a512.png"
"$ASSET_TOOL" png 512 512 30 20 10 255 "$T/b512.png"
post_file "$T/red.png" image/png; post_file "$T/blue.png" image/png
post_file "$T/a512.png" image/png; A512=$(json 'j["id"]')
post_file "$T/b512.png" image/png; B512=$(json 'j["id"]')
post_pack '{"textures": {"moss": "'$A512'"}}'; expect_code 201 "pack of a 512 x 512 texture (1.3 MiB with mips)"
post_pack '{"textures": {"rock": "'$B512'", "bark": "'$RED'"}}'; expect_code 201 "another pack"
check "the cache stays within its 1 MiB once the sets are released" \
    [ "$(metric understory_asset_cache_bytes)" -le 1048576 ]
check "it evicted for the budget" [ "$(metric understory_asset_cache_evictions_total)" -ge 1 ]
post_pack '{"textures": {"bark": "'$BLUE'"}}'; expect_code 201 "a pack of a small texture"
check "the small texture stays decoded" [ "$(metric understory_asset_cache_entries)" -ge 1 ]
sleep 2.5
check "used once, dropped after --asset-idle-s (no request since)" [ "$(metric understory_asset_cache_entries)" = 0 ]
check "counted as expirations" [ "$(metric understory_asset_cache_expirations_total)" -ge 1 ]
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
finish
