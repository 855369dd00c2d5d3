#!/usr/bin/env bash
# Concurrency and lifecycle: concurrent identical requests for an uncached
# scene generate it once (single flight) and all get the same bytes; the
# cache stays within its byte budget; graceful shutdown on SIGTERM (a slow
# upload in flight completes, the server then exits 0 and refuses
# connections) and SIGINT.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"

start_server --render-backend none --threads 8 --cache-mb 8 || exit 1

# ---- single flight: 12 concurrent requests for one new scene
PIDS=
for i in $(seq 1 12); do
    curl -s -o "$TEST_TMP/c$i" -w '%{http_code}\n' "$URL/v1/scenes/4242/height.f32" > "$TEST_TMP/s$i" &
    PIDS="$PIDS $!"
done
wait $PIDS   # not a bare wait: the server is a child too
ok=1
for i in $(seq 1 12); do
    [ "$(cat "$TEST_TMP/s$i")" = 200 ] || ok=0
    cmp -s "$TEST_TMP/c1" "$TEST_TMP/c$i" || ok=0
done
check "12 concurrent requests: all 200, same bytes" [ "$ok" = 1 ]
req GET /metrics
GEN=$(sed -n 's/^understory_scene_generations_total \([0-9]*\)$/\1/p' "$BODY")
MISS=$(sed -n 's/^understory_scene_cache_misses_total \([0-9]*\)$/\1/p' "$BODY")
HITS=$(sed -n 's/^understory_scene_cache_hits_total \([0-9]*\)$/\1/p' "$BODY")
check "generated once (generations=$GEN)" [ "$GEN" = 1 ]
check "one miss (misses=$MISS)" [ "$MISS" = 1 ]
check "eleven hits (hits=$HITS)" [ "$HITS" = 11 ]
# concurrent requests for different blobs of another new scene
PIDS=
for b in height.f32 variant.f32 leaf_layer.f32 height.png instances/bush.bin instances/tree.bin; do
    curl -s -o /dev/null "$URL/v1/scenes/4343/$b" &
    PIDS="$PIDS $!"
done
wait $PIDS
req GET /metrics
GEN=$(sed -n 's/^understory_scene_generations_total \([0-9]*\)$/\1/p' "$BODY")
check "six blobs of a new scene: one more generation ($GEN)" [ "$GEN" = 2 ]

# ---- the cache stays within --cache-mb (8 MiB) while scenes come and go
for s in $(seq 100 115); do
    curl -s -o /dev/null "$URL/v1/scenes/$s/height.f32"
done
req GET /metrics
BYTES=$(sed -n 's/^understory_cache_bytes \([0-9]*\)$/\1/p' "$BODY")
EVICT=$(sed -n 's/^understory_cache_evictions_total \([0-9]*\)$/\1/p' "$BODY")
check "cache bytes $BYTES <= 8 MiB" [ "$BYTES" -le $((8 * 1024 * 1024)) ]
check "evictions happened ($EVICT)" [ "$EVICT" -gt 0 ]
req GET /v1/scenes/100/height.f32
expect_code 200 "evicted scene regenerates"

# ---- graceful SIGTERM with an upload in flight
python3 - "$TEST_TMP/slow.png" <<'PY'
import os, struct, sys, zlib
w = h = 200
def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
raw = b''.join(b'\0' + os.urandom(w * 4) for _ in range(h))
open(sys.argv[1], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0))
                              + chunk(b'IDAT', zlib.compress(raw, 0)) + chunk(b'IEND', b''))
PY
# A client with a keep-alive connection opened before the SIGTERM: its next
# request is still answered during the drain, but with "Connection: close"
# (so a proxy never sends a request into a connection the server is about
# to close), and the one after that finds no listener.
python3 - "$URL" "$TEST_TMP" > "$TEST_TMP/ka.out" 2>&1 <<'PY' &
import http.client, os, sys, time, urllib.parse
u = urllib.parse.urlparse(sys.argv[1]); tmp = sys.argv[2]
c = http.client.HTTPConnection(u.hostname, u.port, timeout=10)
c.request("GET", "/healthz"); r = c.getresponse(); r.read()
first = "%d %s" % (r.status, r.getheader("Connection") or "keep-alive")
open(os.path.join(tmp, "ka.ready"), "w").close()
for _ in range(1000):
    if os.path.exists(os.path.join(tmp, "ka.go")): break
    time.sleep(0.01)
c.request("GET", "/healthz"); r = c.getresponse(); r.read()
second = "%d %s" % (r.status, r.getheader("Connection") or "keep-alive")
try:
    c.request("GET", "/healthz"); r = c.getresponse(); r.read(); third = "answered %d" % r.status
except (ConnectionError, OSError) as e:
    third = "refused"
print(first, "|", second, "|", third)
PY
KA_PID=$!
for i in $(seq 1 200); do [ -f "$TEST_TMP/ka.ready" ] && break; sleep 0.02; done
curl -s -o "$TEST_TMP/slow.out" -w '%{http_code}' --limit-rate 100K --data-binary @"$TEST_TMP/slow.png" \
     "$URL/v1/maps" > "$TEST_TMP/slow.code" &
CURL_PID=$!
sleep 0.7
OLD_URL=$URL
kill -TERM "$SERVER_PID"
sleep 0.3
check "no new connections after SIGTERM" \
      [ "$(curl -s -o /dev/null -w '%{http_code}' --max-time 2 "$OLD_URL/healthz")" = 000 ]
touch "$TEST_TMP/ka.go"
wait "$KA_PID"
KA=$(cat "$TEST_TMP/ka.out")
check "keep-alive connection during the drain: answered once more, then closed ($KA)" \
      [ "$KA" = "200 keep-alive | 200 close | refused" ]
wait "$CURL_PID"
check "upload in flight completed with 201 ($(cat "$TEST_TMP/slow.code"))" [ "$(cat "$TEST_TMP/slow.code")" = 201 ]
stop_server
check "SIGTERM: exit 0 ($SERVER_RC)" [ "$SERVER_RC" = 0 ]
check "upload durable" [ -f "$SERVER_DATA/maps/$(sha256sum "$TEST_TMP/slow.png" | cut -c1-64).png" ]
grep -q "SIGTERM" "$SERVER_LOG" && pass || fail "log names the signal"

# ---- SIGINT
start_server --render-backend none || exit 1
kill -INT "$SERVER_PID"
for i in $(seq 1 100); do kill -0 "$SERVER_PID" 2>/dev/null || break; sleep 0.05; done
wait "$SERVER_PID"
RC=$?
SERVER_PID=
check "SIGINT: exit 0 ($RC)" [ "$RC" = 0 ]
finish
