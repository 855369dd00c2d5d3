#!/usr/bin/env bash
# The render endpoint's plumbing (images themselves: tests/render): requests
# made before the render contexts exist wait for them; PNG of the requested
# size; cached (same bytes, ETag, 304); a full queue answers 503 with
# Retry-After while the HTTP threads keep serving; /readyz names the backend.
# Skips (77) when no render backend starts on this machine.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"

start_server --threads 4 --render-threads 1 --render-queue 1 || exit 1
png_size() { python3 -c "
import struct,sys
d=open(sys.argv[1],'rb').read(24)
assert d[:8]==b'\x89PNG\r\n\x1a\n'
print('%dx%d'%struct.unpack('>II',d[16:24]))" "$1"; }

# right after start: waits (suspended) for the background start-up
req GET "/v1/scenes/13/render.png?width=96&height=54"
if [ "$CODE" = 503 ] && grep -q render_unavailable "$BODY"; then
    echo "no render backend here: $(cat "$BODY")"
    stop_server
    exit 77
fi
expect_code 200 "render right after start"
expect_header Content-Type '^image/png$' "render type"
check "render size 96x54" [ "$(png_size "$BODY")" = 96x54 ]
ETAG=$(header ETag)
MS=$(header X-Render-Ms)
cp "$BODY" "$TEST_TMP/r1.png"
req GET /readyz
expect_code 200 "readyz after start"
check "readyz: render available" [ "$(json 'j["render"]["available"]')" = true ]
check "readyz: backend named" [ -n "$(json 'j["render"]["backend"]')" ]
check "readyz: ready" [ "$(json 'j["status"]')" = ready ]

req GET "/v1/scenes/13/render.png?width=96&height=54"
expect_code 200 "render again"
check "cached render: same bytes" cmp -s "$BODY" "$TEST_TMP/r1.png"
check "cached render: same ETag" [ "$(header ETag)" = "$ETAG" ]
check "cached render: not rendered again" [ "$(header X-Render-Ms)" = "$MS" ]
req GET "/v1/scenes/13/render.png?height=54&width=96" -H "If-None-Match: $ETAG"
expect_code 304 "render If-None-Match"
req GET "/v1/scenes/13/render.png?width=96&height=54&t=0.0&fov=65"
check "explicit defaults: same render" [ "$(header ETag)" = "$ETAG" ]
req GET "/v1/scenes/13/render.png?width=96&height=54&t=3"
expect_code 200 "render at t=3"
check "t changes the ETag" [ "$(header ETag)" != "$ETAG" ]
req GET "/v1/scenes/13/render.png?width=64&height=64&eye=2,2,3&target=7.5,7.5,0&fov=40"
expect_code 200 "render with eye/target/fov"
check "render size 64x64" [ "$(png_size "$BODY")" = 64x64 ]
req GET "/v1/scenes/13/render.png?width=8&height=8&eye=1,1,1&target=1,1,1"
expect_error 400 "eye = target"
req GET "/v1/scenes/13/render.png?map=0000000000000000000000000000000000000000000000000000000000000000"
expect_error 404 "render of an unknown map"

# identical concurrent renders share one job (the queue holds 1: no 503)
req GET /metrics
R0=$(sed -n 's/^understory_renders_total \([0-9]*\)$/\1/p' "$BODY")
PIDS=
for i in 1 2 3 4 5; do
    curl -s -o "$TEST_TMP/same$i.png" -w '%{http_code}' \
         "$URL/v1/scenes/77/render.png?width=200&height=120&t=1.5" > "$TEST_TMP/same$i.code" &
    PIDS="$PIDS $!"
done
wait $PIDS
ok=1
for i in 1 2 3 4 5; do
    [ "$(cat "$TEST_TMP/same$i.code")" = 200 ] || ok=0
    cmp -s "$TEST_TMP/same1.png" "$TEST_TMP/same$i.png" || ok=0
done
check "5 identical concurrent renders: all 200, same bytes" [ "$ok" = 1 ]
req GET /metrics
R1=$(sed -n 's/^understory_renders_total \([0-9]*\)$/\1/p' "$BODY")
check "5 identical concurrent renders: one render ($R0 -> $R1)" [ "$R1" = $((R0 + 1)) ]

# a full queue (1 job) answers 503 + Retry-After; the others render
PIDS=
for i in 1 2 3 4 5 6; do
    curl -s -o "$TEST_TMP/q$i.png" -D "$TEST_TMP/q$i.h" -w '%{http_code}' \
         "$URL/v1/scenes/$((50 + i))/render.png?width=320&height=180" > "$TEST_TMP/q$i.code" &
    PIDS="$PIDS $!"
done
sleep 0.2
check "HTTP threads serve while renders queue" \
      [ "$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 "$URL/healthz")" = 200 ]
wait $PIDS
n200=0; n503=0; retry=1
for i in 1 2 3 4 5 6; do
    c=$(cat "$TEST_TMP/q$i.code")
    [ "$c" = 200 ] && n200=$((n200 + 1))
    if [ "$c" = 503 ]; then
        n503=$((n503 + 1))
        grep -qi '^Retry-After: [0-9]' "$TEST_TMP/q$i.h" || retry=0
        grep -q render_queue_full "$TEST_TMP/q$i.png" || retry=0
    fi
done
check "queue of 1: some 503 ($n503) and some 200 ($n200)" [ "$n503" -ge 1 -a "$n200" -ge 1 ]
check "every 503 is render_queue_full with Retry-After" [ "$retry" = 1 ]
req GET /metrics
check "metrics: renders counted" grep -Eq '^understory_renders_total [1-9]' "$BODY"
check "metrics: rejections counted" grep -Eq '^understory_render_rejected_total [1-9]' "$BODY"
check "metrics: render time histogram" grep -q '^understory_render_seconds_count' "$BODY"
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
finish
