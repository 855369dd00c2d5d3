#!/usr/bin/env bash
# The bad-input catalogue: each case gets its exact 4xx status and a JSON
# error body, the server still answers /healthz afterwards, and nothing is
# stored.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"

start_server --render-backend none --threads 2 || exit 1
Z64=0000000000000000000000000000000000000000000000000000000000000000
N=0
bad() {   # bad STATUS WHAT METHOD PATH [curl args...]
    local want=$1 what=$2 method=$3 path=$4; shift 4
    N=$((N + 1))
    req "$method" "$path" --path-as-is "$@"
    expect_error "$want" "$what"
    expect_healthy "$what"
}

# seeds
bad 400 "seed -1" GET /v1/scenes/-1
bad 400 "seed 4294967296" GET /v1/scenes/4294967296
bad 400 "seed 99999999999999999999" GET /v1/scenes/99999999999999999999
bad 400 "seed 1e3" GET /v1/scenes/1e3
bad 400 "seed abc" GET /v1/scenes/abc/height.f32
bad 400 "seed +5" GET /v1/scenes/%2B5
bad 400 "seed ' 5'" GET /v1/scenes/%205
bad 400 "seed 007 (leading zeros)" GET /v1/scenes/007
bad 400 "seed 0x10" GET /v1/scenes/0x10
bad 400 "empty seed (//)" GET /v1/scenes//height.f32
bad 400 "seed 1.5" GET /v1/scenes/1.5
# unknown things
bad 404 "unknown map" GET "/v1/scenes/1?map=$Z64"
bad 404 "malformed map id" GET "/v1/scenes/1?map=xyz"
bad 404 "uppercase map id" GET "/v1/scenes/1?map=$(printf 'A%.0s' $(seq 64))"
bad 404 "unknown recipe" GET "/v1/scenes/1/height.f32?recipe=$Z64"
bad 404 "unknown kind" GET /v1/scenes/1/instances/fern.bin
bad 404 "unknown blob" GET /v1/scenes/1/normals.f32
bad 404 "unknown map by path" GET "/v1/maps/$Z64"
bad 404 "unknown recipe by path" GET "/v1/recipes/$Z64"
bad 404 "unknown route" GET /v2/scenes/1
bad 404 "deeper than a route" GET /healthz/x
# methods
bad 405 "DELETE scene" DELETE /v1/scenes/1
expect_header Allow '^GET, HEAD, OPTIONS$' "405 Allow on scene"
bad 405 "PUT maps" PUT /v1/maps --data x
expect_header Allow 'POST' "405 Allow on maps lists POST"
bad 405 "POST to a blob" POST /v1/scenes/1/height.f32 --data x
bad 405 "POST healthz" POST /healthz --data x
# query
bad 400 "unknown query key" GET "/v1/scenes/1?mapp=default"
bad 400 "repeated query key" GET "/v1/scenes/1?map=default&map=default"
bad 400 "query on healthz" GET "/healthz?x=1"
# path tricks
bad 400 "dot-dot" GET /web/../server/srv_http.c
bad 400 "encoded dot-dot" GET /web/%2e%2e/server/srv_http.c
bad 400 "encoded dot-dot, upper" GET /web/%2E%2E/%2E%2E/etc/passwd
bad 400 "NUL byte" GET /web/index.html%00.png
bad 400 "bad percent-escape" GET /web/%zz
bad 400 "truncated percent-escape" GET /v1/scenes/1%2
bad 400 "encoded slash" GET /web/a%2Fb
bad 400 "double slash" GET //healthz
bad 400 "control character" GET /web/a%0Ab
bad 414 "overlong path" GET "/web/$(printf 'a%.0s' $(seq 2000))"
bad 400 "dot segment" GET /v1/./scenes/1
# render parameters (validated before anything else; no backend here)
bad 400 "render width 0" GET "/v1/scenes/1/render.png?width=0"
bad 400 "render width 4097" GET "/v1/scenes/1/render.png?width=4097"
bad 400 "render height -1" GET "/v1/scenes/1/render.png?height=-1"
bad 400 "render t nan" GET "/v1/scenes/1/render.png?t=nan"
bad 400 "render t inf" GET "/v1/scenes/1/render.png?t=1e999"
bad 400 "render eye with 2 values" GET "/v1/scenes/1/render.png?eye=1,2"
bad 400 "render target text" GET "/v1/scenes/1/render.png?target=a,b,c"
bad 400 "render fov 0" GET "/v1/scenes/1/render.png?fov=0"
bad 400 "render fov 180" GET "/v1/scenes/1/render.png?fov=180"
bad 400 "render eye == target" GET "/v1/scenes/1/render.png?eye=2,2,2&target=2,2,2"
bad 400 "render vertical view" GET "/v1/scenes/13/render.png?eye=2,2,5&target=2,2,0"
check "vertical view: the message names eye and target" grep -q 'eye (2,2,5) to target (2,2,0) is vertical' "$BODY"
# uploads
printf 'definitely not a png' > "$TEST_TMP/text.bin"
bad 415 "text as map" POST /v1/maps --data-binary @"$TEST_TMP/text.bin"
make_png "$TEST_TMP/ok.png" 16 16 flat
python3 - "$TEST_TMP/ok.png" "$TEST_TMP" <<'PY'
import struct, sys, zlib
d = bytearray(open(sys.argv[1], 'rb').read()); out = sys.argv[2]
c = bytearray(d); c[-20] ^= 0xff                       # damage IDAT -> CRC mismatch
open(out + '/crc.png', 'wb').write(c)
open(out + '/trunc.png', 'wb').write(d[:len(d) // 2])   # truncated
def chunk(t, x): return struct.pack('>I', len(x)) + t + x + struct.pack('>I', zlib.crc32(t + x) & 0xffffffff)
big = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', 5000, 5000, 8, 6, 0, 0, 0))
       + chunk(b'IDAT', zlib.compress(b'\0' * 1000)) + chunk(b'IEND', b''))
open(out + '/huge.png', 'wb').write(big)
PY
bad 422 "PNG with a bad CRC" POST /v1/maps --data-binary @"$TEST_TMP/crc.png"
bad 422 "truncated PNG" POST /v1/maps --data-binary @"$TEST_TMP/trunc.png"
bad 422 "PNG of 5000x5000" POST /v1/maps --data-binary @"$TEST_TMP/huge.png"
bad 400 "empty map upload" POST /v1/maps --data-binary ''
head -c $((16 * 1024 * 1024 + 1)) /dev/zero > "$TEST_TMP/big.bin"
bad 413 "map over 16 MiB" POST /v1/maps --data-binary @"$TEST_TMP/big.bin"
bad 422 "recipe: not JSON" POST /v1/recipes --data-binary '{"extent": [15,'
bad 422 "recipe: out of range" POST /v1/recipes --data-binary '{"foliage":{"tree":{"limit":-1}}}'
check "422 names the field" grep -q 'foliage.tree.limit' "$BODY"
bad 422 "recipe: unknown key" POST /v1/recipes --data-binary '{"colour":"red"}'
check "422 names the key" grep -q 'colour' "$BODY"
bad 422 "recipe: wrong type" POST /v1/recipes --data-binary '{"extent":"big"}'
python3 -c "print('{\"\$comment\": \"' + 'x' * 70000 + '\"}')" > "$TEST_TMP/bigrecipe.json"
bad 413 "recipe over 64 KiB" POST /v1/recipes --data-binary @"$TEST_TMP/bigrecipe.json"
bad 404 "POST to a trailing-slash route" POST /v1/maps/ --data-binary @"$TEST_TMP/ok.png"

check "at least 25 cases ($N)" [ "$N" -ge 25 ]
# nothing was stored
req GET /v1/maps
check "no map stored" [ "$(json 'j["count"]')" = 1 ]
req GET /v1/recipes
check "no recipe stored" [ "$(json 'j["count"]')" = 1 ]
check "no files in the data dir" [ -z "$(find "$SERVER_DATA" -type f)" ]
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
finish
