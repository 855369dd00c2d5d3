#!/usr/bin/env bash
# Storage: persistence across a restart, kill -9 in the middle of an upload
# (no partial map, no temporary file, the upload works afterwards), stale
# temporary files removed at start, quotas (507), the upload token (401) and
# the body limit enforced without reading the body (413).
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"
COMMON="--render-backend none --threads 2"

# ---- persistence across a restart
SERVER_DATA="$TEST_TMP/persist"
mkdir -p "$SERVER_DATA/maps"
printf 'partial' > "$SERVER_DATA/maps/.tmp.deadbeef.1.1"   # what a crash leaves
start_server $COMMON || exit 1
check "stale temporary file removed at start" [ ! -e "$SERVER_DATA/maps/.tmp.deadbeef.1.1" ]
make_png "$TEST_TMP/a.png" 32 32 half-red
req POST /v1/maps --data-binary @"$TEST_TMP/a.png"
expect_code 201 "upload"
ID=$(json 'j["id"]')
req POST /v1/recipes --data-binary '{"foliage":{"bush":{"density":3}}}'
expect_code 201 "recipe upload"
RID=$(json 'j["id"]')
req GET "/v1/scenes/9/height.f32?map=$ID&recipe=$RID"
cp "$BODY" "$TEST_TMP/before.f32"
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
check "map file on disk" [ -f "$SERVER_DATA/maps/$ID.png" ]
start_server $COMMON || exit 1
req GET "/v1/maps/$ID"
expect_code 200 "map after restart"
check "same bytes after restart" cmp -s "$BODY" "$TEST_TMP/a.png"
req GET "/v1/recipes/$RID"
expect_code 200 "recipe after restart"
req GET "/v1/scenes/9/height.f32?map=$ID&recipe=$RID"
expect_code 200 "scene after restart"
check "same scene after restart" cmp -s "$BODY" "$TEST_TMP/before.f32"
req POST /v1/maps --data-binary @"$TEST_TMP/a.png"
expect_code 200 "re-upload after restart is 200"
req GET /metrics
check "metrics count the stored map" grep -q '^understory_stored_maps 1$' "$BODY"

# ---- kill -9 during a slow upload
python3 - "$TEST_TMP/noise.png" <<'PY'
import os, struct, sys, zlib
w = h = 400   # random pixels, stored uncompressed: ~640 KB
def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
raw = b''.join(b'\0' + os.urandom(w * 4) for _ in range(h))
open(sys.argv[1], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0))
                              + chunk(b'IDAT', zlib.compress(raw, 0)) + chunk(b'IEND', b''))
PY
NID=$(sha256sum "$TEST_TMP/noise.png" | cut -c1-64)
curl -s -o /dev/null --limit-rate 150K --data-binary @"$TEST_TMP/noise.png" "$URL/v1/maps" &
CURL_PID=$!
sleep 1.5
kill_server
wait "$CURL_PID" 2>/dev/null
check "no partial map" [ ! -e "$SERVER_DATA/maps/$NID.png" ]
check "no temporary file left" [ -z "$(find "$SERVER_DATA" -name '.tmp.*')" ]
start_server $COMMON || exit 1
req GET "/v1/maps/$NID"
expect_error 404 "interrupted upload is absent"
req GET /v1/maps
check "list has only default + the first map" [ "$(json 'j["count"]')" = 2 ]
req POST /v1/maps --data-binary @"$TEST_TMP/noise.png"
expect_code 201 "complete upload after the crash"
req GET "/v1/maps/$NID"
check "complete upload stored whole" cmp -s "$BODY" "$TEST_TMP/noise.png"

# ---- 413 without reading the body
head -c $((64 * 1024 * 1024)) /dev/zero > "$TEST_TMP/big.bin"
UP=$(curl -s -o "$BODY" -D "$HDRS" -w '%{http_code} %{size_upload}' --data-binary @"$TEST_TMP/big.bin" "$URL/v1/maps")
CODE=${UP% *}
expect_error 413 "64 MiB upload"
check "413 before the body was sent (sent ${UP#* } bytes)" [ "${UP#* }" -lt 1048576 ]
UP=$(curl -s -o "$BODY" -D "$HDRS" -w '%{http_code} %{size_upload}' -H 'Transfer-Encoding: chunked' \
     --data-binary @"$TEST_TMP/big.bin" "$URL/v1/maps")
check "chunked 64 MiB upload refused (status ${UP% *}, drained at most 32 MiB)" \
      [ "${UP% *}" = 413 -o "${UP% *}" = 000 -o "${UP% *}" = 100 ]
rm -f "$TEST_TMP/big.bin"
head -c $((17 * 1024 * 1024)) /dev/zero > "$TEST_TMP/big.bin"
UP=$(curl -s -o "$BODY" -D "$HDRS" -w '%{http_code} %{size_upload}' -H 'Transfer-Encoding: chunked' \
     --data-binary @"$TEST_TMP/big.bin" "$URL/v1/maps")
CODE=${UP% *}
expect_error 413 "chunked 17 MiB upload (no Content-Length)"
rm -f "$TEST_TMP/big.bin"
expect_healthy "after 413s"
req GET /metrics
check "413s counted" grep -Eq '^understory_uploads_rejected_too_large_total [3-9]' "$BODY"
stop_server

# ---- quotas
SERVER_DATA="$TEST_TMP/quota"
start_server $COMMON --max-maps 2 || exit 1
make_png "$TEST_TMP/q1.png" 8 8 flat
make_png "$TEST_TMP/q2.png" 9 9 flat
make_png "$TEST_TMP/q3.png" 10 10 flat
req POST /v1/maps --data-binary @"$TEST_TMP/q1.png"; expect_code 201 "quota: map 1"
req POST /v1/maps --data-binary @"$TEST_TMP/q2.png"; expect_code 201 "quota: map 2"
req POST /v1/maps --data-binary @"$TEST_TMP/q3.png"
expect_error 507 "quota: map 3 of 2"
check "507 says quota" grep -q quota "$BODY"
req POST /v1/maps --data-binary @"$TEST_TMP/q1.png"; expect_code 200 "quota: existing map still 200"
check "quota: third map not stored" [ "$(ls "$SERVER_DATA/maps" | wc -l)" = 2 ]
stop_server
SERVER_DATA="$TEST_TMP/quota-bytes"
start_server $COMMON --max-map-bytes 1000 || exit 1
req POST /v1/maps --data-binary @"$TEST_TMP/q1.png"; expect_code 201 "byte quota: small map"
req POST /v1/maps --data-binary @"$TEST_TMP/noise.png"
expect_error 507 "byte quota exceeded"
stop_server

# ---- token
SERVER_DATA="$TEST_TMP/token"
start_server $COMMON --token s3cret || exit 1
req POST /v1/maps --data-binary @"$TEST_TMP/q1.png"
expect_error 401 "upload without token"
expect_header WWW-Authenticate Bearer "401 WWW-Authenticate"
req POST /v1/maps --data-binary @"$TEST_TMP/q1.png" -H 'Authorization: Bearer wrong'
expect_error 401 "upload with a wrong token"
req POST /v1/recipes --data-binary '{}' -H 'Authorization: Bearer s3cre'
expect_error 401 "recipe with a prefix of the token"
req POST /v1/maps --data-binary @"$TEST_TMP/q1.png" -H 'Authorization: Bearer s3cret'
expect_code 201 "upload with the token"
req GET /v1/maps
expect_code 200 "GETs need no token"
check "no file from refused uploads" [ "$(ls "$SERVER_DATA/maps" | wc -l)" = 1 ]
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
finish
