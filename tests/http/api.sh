#!/usr/bin/env bash
# Every endpoint and its statuses, headers (ETag/304, CORS, cache control,
# content types, gzip), blob bytes equal to `understory generate`, an
# uploaded map whose red half raises the ground, recipes, static routes.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"

start_server --render-backend none --threads 2 --cache-mb 64 || exit 1
ZERO=0000000000000000000000000000000000000000000000000000000000000000

# ---- health, readiness, metrics, OpenAPI
req GET /healthz
expect_code 200 "healthz"
expect_header Content-Type '^application/json' "healthz type"
check "healthz status ok" [ "$(json 'j["status"]')" = ok ]
check "healthz version" [ "$(json 'j["version"]')" = "$("$UNDERSTORY_BIN" --version)" ]
wait_readyz 60 || fail "readyz never 200"
req GET /readyz
expect_code 200 "readyz"
check "readyz: render unavailable with --render-backend none" [ "$(json 'j["render"]["available"]')" = false ]
check "readyz: says why" [ -n "$(json 'j["render"]["error"]')" ]
check "readyz: degraded" [ "$(json 'j["status"]')" = degraded ]
check "readyz: store backend" [ "$(json 'j["store"]["backend"]')" = dir ]
req GET /openapi.json
expect_code 200 "openapi"
expect_header Content-Type '^application/json' "openapi type"
python3 - "$BODY" <<'PY' && pass || fail "openapi.json: not OpenAPI 3.1 listing every route"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["openapi"].startswith("3.1"), j["openapi"]
paths = set(j["paths"])
need = ["/healthz", "/readyz", "/metrics", "/openapi.json", "/v1/maps", "/v1/maps/{id}",
        "/v1/recipes", "/v1/recipes/{id}", "/v1/scenes/{seed}", "/v1/scenes/{seed}/height.f32",
        "/v1/scenes/{seed}/variant.f32", "/v1/scenes/{seed}/leaf_layer.f32",
        "/v1/scenes/{seed}/height.png", "/v1/scenes/{seed}/instances/{kind}.bin",
        "/v1/scenes/{seed}/render.png", "/", "/web/{path}", "/vendor/{package}/{path}",
        "/assets/index.json", "/assets/{path}"]
missing = [p for p in need if p not in paths]
assert not missing, missing
for p, item in j["paths"].items():
    for m, op in item.items():
        if m in ("get", "post", "head", "options"):
            assert "responses" in op and op["responses"], (p, m)
PY

# ---- the default map and recipe
req GET /v1/maps/default
expect_code 200 "default map"
expect_header Content-Type '^image/png$' "default map type"
check "default map bytes = assets/default-map.png" cmp -s "$BODY" "$SRC/assets/default-map.png"
req GET /v1/recipes/default
expect_code 200 "default recipe"
"$UNDERSTORY_BIN" recipe > "$TEST_TMP/recipe-default.json" 2>/dev/null
python3 - "$BODY" "$TEST_TMP/recipe-default.json" <<'PY' && pass || fail "default recipe = understory recipe"
import json, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if not k.startswith("$")}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
a = strip(json.load(open(sys.argv[1]))); b = strip(json.load(open(sys.argv[2])))
assert a == b
assert "foliage" in a and "extent" in a
PY
req GET /v1/maps
expect_code 200 "map list"
check "map list has default" [ "$(json 'j["maps"][0]["id"]')" = default ]

# ---- manifest and blobs equal `understory generate`
"$UNDERSTORY_BIN" generate --seed 13 --out "$TEST_TMP/gen13" >/dev/null 2>&1 || fail "generate failed"
req GET /v1/scenes/13
expect_code 200 "manifest"
expect_header Content-Type '^application/json' "manifest type"
expect_header Cache-Control 'max-age=60' "manifest of default inputs revalidates"
expect_header Access-Control-Allow-Origin '^\*$' "manifest CORS"
ETAG=$(header ETag)
check "manifest strong ETag" [ "${ETAG:0:1}" = '"' ]
cp "$BODY" "$TEST_TMP/manifest13.json"
python3 - "$BODY" "$TEST_TMP/gen13/manifest.json" <<'PY' && pass || fail "manifest = generate's except urls"
import json, sys
s = json.load(open(sys.argv[1])); g = json.load(open(sys.argv[2]))
urls = []
def strip(x):
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            if k == "url":
                urls.append(v)
            else:
                out[k] = strip(v)
        return out
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
# the service's manifest ends with "glb" (made on request; no file beside a
# file manifest): the same keys before it
keys = list(s)
assert keys[-1] == "glb" and keys[:-1] == list(g), keys
assert s["glb"] == {"url": "/v1/scenes/13/scene.glb?map=default&recipe=default", "type": "model/gltf-binary"}, s["glb"]
del s["glb"]
a = strip(s); server_urls = list(urls); b = strip(g)
assert a == b, "differ"
assert len(server_urls) >= 8, server_urls
for u in server_urls:
    assert u.startswith("/v1/scenes/13/") and u.endswith("?map=default&recipe=default"), u
PY
for b in height.f32 variant.f32 leaf_layer.f32 height.png instances/sapling.bin instances/bush.bin \
         instances/shrub.bin instances/tree.bin; do
    req GET "/v1/scenes/13/$b"
    expect_code 200 "blob $b"
    check "blob $b bytes = generate" cmp -s "$BODY" "$TEST_TMP/gen13/$b"
    if [ "$b" = height.png ]; then
        expect_header Content-Type '^image/png$' "blob $b type"
    else
        expect_header Content-Type '^application/octet-stream$' "blob $b type"
    fi
done
# every url the manifest lists answers with the bytes of the named file
python3 -c "
import json
def walk(x):
    if isinstance(x, dict):
        for k, v in x.items():
            if k == 'url': print(v)
            else: walk(v)
    elif isinstance(x, list):
        for v in x: walk(v)
walk(json.load(open('$TEST_TMP/manifest13.json')))" > "$TEST_TMP/urls"
while read -r u; do
    case "$u" in
    */scene.glb\?*)
        # this server does not render (--render-backend none): the GLB is
        # refused, never replaced (tests/gltf/test_route.mjs serves it)
        req GET "$u"
        expect_error 503 "manifest glb url without a renderer"
        expect_header Retry-After '^[0-9]+$' "manifest glb url: Retry-After"
        check "manifest glb url: render_unavailable" grep -q render_unavailable "$BODY" ;;
    *)
        c=$(curl -s -o /dev/null -w '%{http_code}' "$URL$u")
        check "manifest url $u answers 200" [ "$c" = 200 ] ;;
    esac
done < "$TEST_TMP/urls"

# ---- ETag / If-None-Match / content addressing
req GET /v1/scenes/13/height.f32
BETAG=$(header ETag)
req GET /v1/scenes/13/height.f32 -H "If-None-Match: $BETAG"
expect_code 304 "blob If-None-Match"
check "304 has no body" [ ! -s "$BODY" ]
expect_header ETag "^$BETAG\$" "304 carries the ETag"
req GET /v1/scenes/13/height.f32 -H "If-None-Match: \"nope\", W/$BETAG"
expect_code 304 "If-None-Match list with a weak form"
req GET /v1/scenes/13/height.f32 -H 'If-None-Match: "other"'
expect_code 200 "If-None-Match mismatch"
req GET /v1/scenes/13 -H "If-None-Match: $ETAG"
expect_code 304 "manifest If-None-Match"
req GET /v1/scenes/14/height.f32
check "other seed, other ETag" [ "$(header ETag)" != "$BETAG" ]
MAPID=$(sha256sum "$SRC/assets/default-map.png" | cut -c1-64)
RECID=$(curl -s -X POST --data-binary @"$TEST_TMP/recipe-default.json" "$URL/v1/recipes" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
check "default recipe id is 64 hex" [ "${#RECID}" = 64 ]
req GET "/v1/scenes/13/height.f32?map=$MAPID&recipe=$RECID"
expect_code 200 "content-addressed blob"
expect_header Cache-Control '^public, max-age=31536000, immutable$' "content-addressed blob is immutable"
check "content-addressed blob = default blob" cmp -s "$BODY" "$TEST_TMP/gen13/height.f32"
req GET "/v1/scenes/13?map=$MAPID&recipe=$RECID"
expect_header Cache-Control 'immutable' "content-addressed manifest is immutable"
check "its urls carry the ids" grep -q "map=$MAPID&recipe=$RECID" "$BODY"
req GET "/v1/scenes/13/height.f32?map=$MAPID"
expect_header Cache-Control '^public, max-age=60$' "recipe=default is not immutable"

# ---- gzip
req GET /v1/scenes/13/height.f32 -H 'Accept-Encoding: gzip'
expect_code 200 "gzip blob"
expect_header Content-Encoding '^gzip$' "gzip blob encoding"
expect_header Vary 'Accept-Encoding' "gzip blob Vary"
check "gzip blob decodes to the bytes" sh -c "gzip -dc < '$BODY' | cmp -s - '$TEST_TMP/gen13/height.f32'"
check "gzip ETag differs" [ "$(header ETag)" != "$BETAG" ]
req GET /v1/scenes/13/height.f32 -H 'Accept-Encoding: gzip;q=0, identity'
expect_no_header Content-Encoding "q=0 refuses gzip"
req GET /v1/scenes/13/height.f32 -H 'Accept-Encoding: *;q=1, gzip;q=0'
expect_no_header Content-Encoding "explicit gzip;q=0 wins over *"
req GET /v1/scenes/13/height.f32 -H 'Accept-Encoding: *'
expect_header Content-Encoding '^gzip$' "* accepts gzip"
req GET /v1/scenes/13/height.png -H 'Accept-Encoding: gzip'
expect_no_header Content-Encoding "PNG is not gzipped again"
req GET /v1/scenes/13 -H 'Accept-Encoding: br, gzip'
check "manifest with gzip accepted still JSON" sh -c "gzip -dc < '$BODY' 2>/dev/null | python3 -m json.tool >/dev/null 2>&1 || python3 -m json.tool < '$BODY' >/dev/null 2>&1"
req GET /v1/maps -H 'Accept-Encoding: gzip'
expect_no_header Content-Encoding "small bodies are not compressed"

# ---- HEAD, OPTIONS, CORS
head_req /v1/scenes/13/height.f32
expect_code 200 "HEAD blob"
expect_header Content-Length '^262144$' "HEAD Content-Length"
req OPTIONS /v1/maps -H 'Origin: http://example.com' -H 'Access-Control-Request-Method: POST'
expect_code 204 "preflight"
expect_header Access-Control-Allow-Origin '^\*$' "preflight origin"
expect_header Access-Control-Allow-Methods 'POST' "preflight methods"
expect_header Access-Control-Allow-Headers 'Authorization' "preflight headers"
req GET /v1/maps/default -H 'Origin: http://example.com'
expect_header Access-Control-Allow-Origin '^\*$' "CORS on GET"

# ---- upload -> scene -> blob: the ground follows the map's red channel
make_png "$TEST_TMP/half.png" 64 64 half-red
req POST /v1/maps --data-binary @"$TEST_TMP/half.png" -H 'Content-Type: image/png'
expect_code 201 "map upload"
ID=$(json 'j["id"]')
check "map id = sha256" [ "$ID" = "$(sha256sum "$TEST_TMP/half.png" | cut -c1-64)" ]
check "map size" [ "$(json 'j["width"]')x$(json 'j["height"]')" = 64x64 ]
check "map url" [ "$(json 'j["url"]')" = "/v1/maps/$ID" ]
expect_header Location "^/v1/maps/$ID\$" "upload Location"
req POST /v1/maps --data-binary @"$TEST_TMP/half.png"
expect_code 200 "same map again"
check "same id" [ "$(json 'j["id"]')" = "$ID" ]
req GET "/v1/maps/$ID"
expect_code 200 "get map"
check "map bytes back" cmp -s "$BODY" "$TEST_TMP/half.png"
expect_header Cache-Control immutable "uploaded map is immutable"
req GET /v1/maps
check "map list has the upload" grep -q "$ID" "$BODY"
req GET "/v1/scenes/5/height.f32?map=$ID"
expect_code 200 "blob with uploaded map"
python3 - "$BODY" <<'PY' && pass || fail "ground higher where red = 255 (left half)"
import struct, sys
d = open(sys.argv[1], 'rb').read(); n = 256
h = struct.unpack('<%df' % (n * n), d)
# columns run along +x; red = 255 on the image's left half = low x
left = sum(h[j * n + i] for j in range(n) for i in range(0, 110)) / (110 * n)
right = sum(h[j * n + i] for j in range(n) for i in range(146, 256)) / (110 * n)
assert left > right + 1.0, (left, right)
PY
"$UNDERSTORY_BIN" generate --seed 5 --map "$TEST_TMP/half.png" --out "$TEST_TMP/gen5" >/dev/null 2>&1
check "uploaded-map blob = generate --map" cmp -s "$BODY" "$TEST_TMP/gen5/height.f32"
req GET "/v1/scenes/5/instances/bush.bin?map=$ID"
check "uploaded-map instances = generate --map" cmp -s "$BODY" "$TEST_TMP/gen5/instances/bush.bin"

# ---- recipes
printf '{"foliage":{"tree":{"limit":5}}}' > "$TEST_TMP/r.json"
req POST /v1/recipes --data-binary @"$TEST_TMP/r.json"
expect_code 201 "recipe upload"
RID=$(json 'j["id"]')
check "recipe url" [ "$(json 'j["url"]')" = "/v1/recipes/$RID" ]
printf '{ "foliage" : { "tree" : { "limit" : 5 } } , "$comment": "same recipe"}' > "$TEST_TMP/r2.json"
req POST /v1/recipes --data-binary @"$TEST_TMP/r2.json"
expect_code 200 "equal recipe, other JSON"
check "same recipe id" [ "$(json 'j["id"]')" = "$RID" ]
req GET "/v1/recipes/$RID"
expect_code 200 "get recipe"
check "stored recipe is complete" [ "$(json 'j["foliage"]["tree"]["limit"]')" = 5 ]
expect_header Cache-Control immutable "recipe by id is immutable"
req GET /v1/recipes
check "recipe list has it" grep -q "$RID" "$BODY"
req GET "/v1/scenes/13/instances/tree.bin?recipe=$RID"
expect_code 200 "scene with recipe"
check "tree limit 5 -> 5 instances" [ "$(stat -c %s "$BODY")" = $((5 * 64)) ]
"$UNDERSTORY_BIN" generate --seed 13 --recipe "$TEST_TMP/r.json" --out "$TEST_TMP/gen13r" >/dev/null 2>&1
check "recipe blob = generate --recipe" cmp -s "$BODY" "$TEST_TMP/gen13r/instances/tree.bin"
req GET "/v1/scenes/13?recipe=$RID&map=$ID"
expect_code 200 "manifest with both ids"

# ---- metrics
req GET /metrics
expect_code 200 "metrics"
expect_header Content-Type '^text/plain' "metrics type"
for m in understory_http_requests_total understory_http_request_duration_seconds_bucket \
         understory_scene_cache_hits_total understory_scene_cache_misses_total understory_cache_bytes \
         understory_scene_generation_seconds_count understory_stored_maps understory_render_queue_depth; do
    check "metrics has $m" grep -q "^$m" "$BODY"
done
check "metrics: route/status label" grep -q 'understory_http_requests_total{route="blob",status="200"}' "$BODY"
check "metrics: one stored map" grep -q '^understory_stored_maps 1$' "$BODY"

# ---- static routes and assets
req GET /
if [ -f "$SRC/web/index.html" ]; then
    expect_code 200 "/"
    expect_header Content-Type '^text/html' "/ type"
    check "/ = web/index.html" cmp -s "$BODY" "$SRC/web/index.html"
    WETAG=$(header ETag)
    req GET /web/index.html -H "If-None-Match: $WETAG"
    expect_code 304 "/web/index.html revalidation"
fi
req GET /web/nope.html
expect_error 404 "missing web file"
req GET /vendor/left-pad/index.js
expect_error 404 "vendor package not on the allowlist"
if [ -f "$SRC/node_modules/gl-matrix/package.json" ]; then
    req GET /vendor/gl-matrix/package.json
    expect_code 200 "vendor gl-matrix"
fi
req GET /assets/index.json
expect_code 200 "assets index"
A=$(json 'j["files"][0]["path"]' 2>/dev/null)
if [ -n "$A" ]; then
    req GET "/assets/$A"
    expect_code 200 "asset $A"
    AETAG=$(header ETag)
    req GET "/assets/$A" -H "If-None-Match: $AETAG"
    expect_code 304 "asset revalidation"
else
    fail "assets index lists no file"
fi
req GET /assets/textures/nope.png
expect_error 404 "missing asset"

# ---- render without a backend: 503 with a clear message, everything else works
req GET /v1/scenes/13/render.png
expect_error 503 "render without backend"
check "render 503 says so" grep -qi "render" "$BODY"
expect_header Retry-After '^[0-9]+$' "503 Retry-After"
req GET "/v1/scenes/13/render.png?width=0"
expect_error 400 "render width=0 is 400 even without a backend"

stop_server
check "SIGTERM exits 0" [ "$SERVER_RC" = 0 ]
finish
