#!/usr/bin/env bash
# scaleout.sh - Understory scaled out on loopback: a private redis-server,
# three `understory serve --store redis://...` replicas and nginx started from
# deploy/nginx.conf itself (its ${...} placeholders filled in with envsubst:
# loopback ports and temp paths). Checks, in order:
#   1. upload through the proxy; manifest, every blob and a render through
#      the proxy; the second fetch of each is an nginx cache HIT with the
#      same bytes; the proxy's bytes equal a replica's;
#   2. a map uploaded to replica A directly is served by replicas B and C;
#   3. body limit: 16 MiB + 1 is refused by the proxy with the API's JSON 413;
#   4. Redis stopped: uploads give 503 (direct and through the proxy), cached
#      scenes are still served (nginx cache and a replica's own cache),
#      scenes of the default map too; Redis restarted on the same port:
#      uploads work again without restarting the replicas;
#   5. graceful shutdown: a render in flight on a replica that gets SIGTERM
#      completes, the replica then refuses connections and exits 0;
#   6. failover: replicas killed (SIGKILL, then SIGTERM) during a bounded
#      loop of uncached GETs through the proxy: zero failed requests.
# Usage: scaleout.sh [UNDERSTORY_BIN]   (CTest passes it through the env)
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
. "$here/lib.sh"
BIN=${1:-${UNDERSTORY_BIN:-}}
[ -x "$BIN" ] || { echo "usage: $0 path/to/understory (or set UNDERSTORY_BIN)"; exit 2; }
need redis-server redis-cli nginx curl python3 envsubst sha256sum
trap deploy_cleanup EXIT

sha() { sha256sum "$1" | cut -c1-64; }

# GET URL OUT -> prints "status cache_status content_type"
get() {
    curl -s -o "$2" -D "$2.h" --max-time 30 "$1" >/dev/null || true
    local st cs ct
    st=$(awk 'NR==1{print $2}' "$2.h")
    cs=$(tr -d '\r' < "$2.h" | awk -F': ' 'tolower($1)=="x-cache-status"{print $2}')
    ct=$(tr -d '\r' < "$2.h" | awk -F': ' 'tolower($1)=="content-type"{print $2}')
    echo "${st:-000} ${cs:--} ${ct:--}"
}
post_map() {   # URL FILE OUT -> status
    curl -s -o "$3" -w '%{http_code}' --max-time 30 -H 'Content-Type: image/png' \
        --data-binary @"$2" "$1/v1/maps" || echo 000
}

# A small RGBA PNG made here (python3's zlib), different per `variant`.
make_png() {   # OUT WIDTH HEIGHT VARIANT
    "$PY" - "$@" <<'PY'
import struct, sys, zlib
out, w, h, v = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
rows = b"".join(b"\0" + bytes(((x * 255 // max(w - 1, 1) + v * 37) & 255, (y * 255 // max(h - 1, 1)) & 255,
                                (x ^ y ^ v) & 255, 255) [i] for x in range(w) for i in range(4))
                for y in range(h))
def chunk(t, d):
    return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)) \
      + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")
open(out, "wb").write(png)
PY
}
json_field() {   # FILE KEY -> value of a top-level key
    "$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"
}

log "redis, three replicas, nginx"
redis_start
for n in 1 2 3; do start_replica $n; done
for n in 1 2 3; do wait_replica $n; done
start_nginx "${RURL[1]#http://}" "${RURL[2]#http://}" "${RURL[3]#http://}"
log "proxy $PROXY -> ${RURL[*]}, redis port $REDIS_PORT"

# ---- 1. upload + fetch through the proxy; cache hits ----------------------
make_png "$T/map1.png" 48 40 1
st=$(post_map "$PROXY" "$T/map1.png" "$T/up1.json")
check "upload through the proxy: 201 (got $st)" [ "$st" = 201 ]
MAP1=$(json_field "$T/up1.json" id 2>/dev/null || echo none)
check "map id is the SHA-256 of the bytes" [ "$MAP1" = "$(sha "$T/map1.png")" ]
st=$(post_map "$PROXY" "$T/map1.png" "$T/up1b.json")
check "same upload again: 200 (got $st)" [ "$st" = 200 ]

SCENE="/v1/scenes/7?map=$MAP1"
r1=$(get "$PROXY$SCENE" "$T/m1"); r2=$(get "$PROXY$SCENE" "$T/m2")
check "manifest through the proxy: 200 MISS ($r1)" [ "${r1% *}" = "200 MISS" ]
check "manifest again: 200 HIT ($r2)" [ "${r2% *}" = "200 HIT" ]
check "cached manifest has the same bytes" cmp -s "$T/m1" "$T/m2"

# Every blob the manifest names: twice through the proxy, once from replica 2.
"$PY" - "$T/m1" > "$T/urls" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
urls = [g["url"] for g in m["grids"].values()] + [m["height_png"]["url"]]
urls += [f["url"] for f in m["foliage"] if "url" in f]
print("\n".join(urls))
PY
nblob=0; bad=0
while read -r u; do
    nblob=$((nblob + 1))
    a=$(get "$PROXY$u" "$T/b1"); b=$(get "$PROXY$u" "$T/b2")
    curl -s -o "$T/b3" "${RURL[2]}$u"
    if [ "${a% *}" != "200 MISS" ] || [ "${b% *}" != "200 HIT" ] || ! cmp -s "$T/b1" "$T/b2" || ! cmp -s "$T/b1" "$T/b3"; then
        echo "  blob $u: first '$a', second '$b'"; bad=$((bad + 1))
    fi
done < "$T/urls"
check "$nblob blobs: MISS then HIT, same bytes as a replica's ($bad bad)" [ "$bad" = 0 -a "$nblob" -ge 5 ]

RENDER="/v1/scenes/7/render.png?map=$MAP1&width=96&height=64"
r1=$(get "$PROXY$RENDER" "$T/p1")
if [ "${r1%% *}" = 200 ]; then
    r2=$(get "$PROXY$RENDER" "$T/p2")
    check "render through the proxy: 200 MISS image/png ($r1)" [ "$r1" = "200 MISS image/png" ]
    check "render again: 200 HIT ($r2)" [ "${r2% *}" = "200 HIT" ]
    check "render is a PNG, same bytes when cached" \
        bash -c "head -c 8 '$T/p1' | od -An -tx1 | tr -d ' \n' | grep -q 89504e470d0a1a0a && cmp -s '$T/p1' '$T/p2'"
else
    echo "SKIP render checks: GET render.png answered '$r1' ($(head -c 200 "$T/p1"))"
fi
# Conditional request answered by nginx from its cache.
etag=$(tr -d '\r' < "$T/m2.h" | awk -F': ' 'tolower($1)=="etag"{print $2}')
st=$(curl -s -o /dev/null -w '%{http_code}' -H "If-None-Match: $etag" "$PROXY$SCENE")
check "If-None-Match with the cached ETag: 304 through the proxy (got $st, etag $etag)" [ -n "$etag" -a "$st" = 304 ]
# gzip clients get their own cache entry (the server compresses for them).
u=$(head -1 "$T/urls")
g1=$(curl -s -o "$T/z1" -D - -H 'Accept-Encoding: gzip' "$PROXY$u" | tr -d '\r' | awk -F': ' 'tolower($1)=="x-cache-status"||tolower($1)=="content-encoding"{printf "%s ", $2}')
g2=$(curl -s -o "$T/z2" -D - -H 'Accept-Encoding: gzip, deflate, br' "$PROXY$u" | tr -d '\r' | awk -F': ' 'tolower($1)=="x-cache-status"||tolower($1)=="content-encoding"{printf "%s ", $2}')
check "gzip variant: MISS then HIT for another gzip client ($g1/ $g2)" \
    bash -c "echo '$g1' | grep -q MISS && echo '$g2' | grep -q HIT && cmp -s '$T/z1' '$T/z2'"
# Stored maps by id are immutable: cached too.
r1=$(get "$PROXY/v1/maps/$MAP1" "$T/g1"); r2=$(get "$PROXY/v1/maps/$MAP1" "$T/g1b")
check "GET /v1/maps/{id} through the proxy: MISS then HIT ($r1, $r2)" [ "${r1% *}" = "200 MISS" -a "${r2% *}" = "200 HIT" ]
check "the map comes back byte for byte" cmp -s "$T/g1b" "$T/map1.png"
# A different query is a different cache entry.
r3=$(get "$PROXY/v1/scenes/8?map=$MAP1" "$T/m3")
check "another seed: MISS ($r3)" [ "${r3% *}" = "200 MISS" ]

# ---- 2. shared store: upload to A, read from B and C ------------------------
make_png "$T/map2.png" 32 32 2
st=$(post_map "${RURL[1]}" "$T/map2.png" "$T/up2.json")
MAP2=$(sha "$T/map2.png")
check "upload to replica 1 directly: 201 (got $st)" [ "$st" = 201 ]
curl -s -o "$T/g2" "${RURL[2]}/v1/maps/$MAP2"
check "replica 2 serves the map uploaded to replica 1" cmp -s "$T/g2" "$T/map2.png"
r=$(get "${RURL[3]}/v1/scenes/3?map=$MAP2" "$T/s3")
check "replica 3 generates a scene with it ($r)" [ "${r%% *}" = 200 ]
curl -s -o "$T/list" "${RURL[3]}/v1/maps"
check "replica 3 lists both maps" bash -c "grep -q '$MAP1' '$T/list' && grep -q '$MAP2' '$T/list'"

# ---- 3. body limit at the proxy ---------------------------------------------
head -c $((16 * 1024 * 1024 + 1)) /dev/zero > "$T/big"
st=$(curl -s -o "$T/big.out" -w '%{http_code}' -H 'Content-Type: image/png' --data-binary @"$T/big" "$PROXY/v1/maps")
check "16 MiB + 1 upload: 413 from the proxy (got $st)" [ "$st" = 413 ]
check "413 body is the API's JSON error" grep -q '"payload_too_large"' "$T/big.out"

# ---- 4. Redis outage ----------------------------------------------------------
# Warm replica 2's own scene cache with a scene the proxy has not seen.
curl -s -o "$T/direct1" "${RURL[2]}/v1/scenes/11?map=$MAP1"
redis_stop
log "redis stopped"
make_png "$T/map3.png" 40 24 3
st=$(post_map "$PROXY" "$T/map3.png" "$T/up3.json")
check "Redis down: upload through the proxy gives 503 (got $st)" [ "$st" = 503 ]
check "the 503 body names the store" grep -q 'store' "$T/up3.json"
st=$(post_map "${RURL[1]}" "$T/map3.png" "$T/up3d.json")
check "Redis down: upload to a replica gives 503 (got $st)" [ "$st" = 503 ]
r=$(get "$PROXY$SCENE" "$T/m4")
check "Redis down: cached manifest still served by the proxy ($r)" [ "${r% *}" = "200 HIT" ]
check "Redis down: cached manifest has the same bytes" cmp -s "$T/m1" "$T/m4"
curl -s -o "$T/direct2" -w '%{http_code}' "${RURL[2]}/v1/scenes/11?map=$MAP1" > "$T/direct2.st"
check "Redis down: replica 2 serves the scene from its own cache ($(cat "$T/direct2.st"))" \
    bash -c "[ \"\$(cat '$T/direct2.st')\" = 200 ] && cmp -s '$T/direct1' '$T/direct2'"
fails=0
# Requests that need the store (a map no replica has cached: map3, whose
# upload just failed) answer 503; they must not make nginx mark the replicas
# down (no failover on 503), or requests that need no store would get 502
# "no live upstreams".
MAPX=$(sha "$T/map3.png")
fails=0; n503=0
for s in 21 22 23 24 25 26; do
    r=$(get "$PROXY/v1/scenes/$s?map=$MAPX" "$T/x")
    [ "${r%% *}" = 503 ] && n503=$((n503 + 1))
    r=$(get "$PROXY/v1/scenes/$s/render.png?map=$MAPX&width=16&height=16" "$T/x")
    [ "${r%% *}" = 503 ] && n503=$((n503 + 1))
    r=$(get "$PROXY/v1/scenes/$s" "$T/x")             # default map: no store needed
    [ "${r%% *}" = 200 ] || { fails=$((fails + 1)); echo "  default-map scene $s: $r"; }
done
check "Redis down: scenes and renders of an uncached map give 503 ($n503 of 12)" [ "$n503" = 12 ]
check "Redis down: default-map scenes keep working through the proxy ($fails failed)" [ "$fails" = 0 ]
code=$(curl -s -o "$T/readyz.json" -w '%{http_code}' "${RURL[1]}/readyz")
check "Redis down: /readyz stays 200 (degraded, store unavailable), so replicas stay in rotation" \
    python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (sys.argv[2] == "200" and j["status"] == "degraded" and j["store"]["available"] is False))' "$T/readyz.json" "$code"

redis_start   # same port
log "redis restarted"
st=000
for i in $(seq 1 50); do
    st=$(post_map "$PROXY" "$T/map3.png" "$T/up3.json")
    [ "$st" = 201 ] && break
    sleep 0.2
done
check "Redis back: upload through the proxy works again, no replica restarted (got $st after $i tries)" [ "$st" = 201 ]
MAP3=$(sha "$T/map3.png")
ok=0
for n in 1 2 3; do curl -s -o "$T/g3" "${RURL[$n]}/v1/maps/$MAP3" && cmp -s "$T/g3" "$T/map3.png" && ok=$((ok + 1)); done
check "every replica serves the new upload ($ok of 3)" [ "$ok" = 3 ]

# ---- 5. graceful shutdown of one replica (SIGTERM with a request in flight)
KEEP_JOB=1 start_replica 4
wait_replica 4
inflight() {   # requests being processed, besides the /metrics request itself
    local v
    v=$(curl -s --max-time 5 "${RURL[4]}/metrics" | awk '$1=="understory_http_inflight_requests"{print int($2)}')
    echo $(( ${v:-1} - 1 ))
}
render_up=0
render_ready "${RURL[4]}" && render_up=1
# A render takes seconds on llvmpipe: long enough to be caught in flight.
curl -s -o "$T/inflight.png" -w '%{http_code}' --max-time 60 \
    "${RURL[4]}/v1/scenes/99/render.png?width=640&height=480" > "$T/inflight.st" &
cpid=$!
for i in $(seq 1 100); do [ "$(inflight)" -ge 1 ] && break; sleep 0.05; done
busy=$(inflight)
kill -TERM "${RPID[4]}"
sleep 0.2
check "while draining, the replica takes no new connection" \
    bash -c "! curl -s -o /dev/null --max-time 2 '${RURL[4]}/healthz'"
wait "$cpid" || true
rc=0; wait "${RPID[4]}" || rc=$?
st=$(cat "$T/inflight.st")
if [ "$render_up" = 1 ]; then
    check "a request was in flight at SIGTERM ($busy)" [ "$busy" -ge 1 ]
    check "the render in flight at SIGTERM completes (got $st)" [ "$st" = 200 ]
else
    echo "SKIP in-flight render at SIGTERM: rendering not available on this machine (got $st)"
fi
check "replica exits 0 after SIGTERM (rc $rc)" [ "$rc" = 0 ]
check "stopped replica refuses connections" bash -c "! curl -s -o /dev/null --max-time 2 '${RURL[4]}/healthz'"

# ---- 6. failover under load ---------------------------------------------------
# One curl process fetching N uncached manifests (each goes to a replica)
# and /healthz, sequentially over keep-alive; replicas die in the middle.
loop() {   # FIRST_SEED COUNT OUT
    local s args=()
    for s in $(seq "$1" $(($1 + $2 - 1))); do
        args+=(-o /dev/null "$PROXY/v1/scenes/$s?map=$MAP1" -o /dev/null "$PROXY/healthz")
    done
    curl -s --max-time 60 -w '%{http_code}\n' "${args[@]}" > "$3" 2>/dev/null || true
}
# Uploads during the same time: distinct small maps, each must be stored
# (201) even when nginx sent it to the replica that died (it resends
# uploads: content addressed, so idempotent).
"$PY" - "$T" <<'PY'
import struct, sys, zlib
def png(path, v):
    w = h = 8
    rows = b"".join(b"\0" + bytes((v, x * 32, y * 32, 255) [i] for x in range(w) for i in range(4)) for y in range(h))
    c = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + c(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
                           + c(b"IDAT", zlib.compress(rows)) + c(b"IEND", b""))
for v in range(40):
    png("%s/up%02d.png" % (sys.argv[1], v), 100 + v)
PY
uploads() {   # FIRST COUNT OUT
    local v
    for v in $(seq "$1" $(($1 + $2 - 1))); do
        post_map "$PROXY" "$T/up$(printf %02d "$v").png" "$T/upl.json"; echo
        sleep 0.05
    done > "$3"
}
run_loop_kill() {   # SIGNAL REPLICA FIRST_SEED UPLOAD_FIRST
    local t0 n200 total
    loop "$3" 120 "$T/loop.$2" &
    local lp=$!
    uploads "$4" 20 "$T/uploads.$2" &
    local up=$!
    sleep 0.4
    local running=0
    kill -0 "$lp" 2>/dev/null && running=1
    kill "-$1" "${RPID[$2]}" 2>/dev/null || true
    wait "$lp" || true
    wait "$up" || true
    { wait "${RPID[$2]}"; } 2>/dev/null || true
    # Stored: answered 201, or 200 when nginx resent an upload the dying
    # replica had stored but not answered (a second put of an id is 200);
    # and each map then reads back by its id (the SHA-256 of its bytes).
    local uok nread v id
    uok=$(grep -c '^20[01]$' "$T/uploads.$2" || true)
    nread=0
    for v in $(seq "$4" $(($4 + 19))); do
        id=$(sha256sum "$T/up$(printf %02d "$v").png" | cut -c1-64)
        [ "$(get "$PROXY/v1/maps/$id" "$T/upget")" = "200 MISS image/png" ] && nread=$((nread + 1))
    done
    check "SIG$1 replica $2 during 20 uploads through the proxy: $((20 - uok)) not stored ($(sort "$T/uploads.$2" | uniq -c | tr -s ' \n' ' '))" [ "$uok" = 20 ]
    check "SIG$1 replica $2: the 20 uploaded maps read back by id through the proxy ($nread)" [ "$nread" = 20 ]
    check "replica $2 got SIG$1 while the loop was running" [ "$running" = 1 ]
    total=$(wc -l < "$T/loop.$2")
    n200=$(grep -c '^200$' "$T/loop.$2" || true)
    check "SIG$1 replica $2 during $total GETs through the proxy: $((total - n200)) failed" \
        [ "$total" = 240 -a "$n200" = 240 ]
    # Requests nginx moved to another replica show two upstream addresses.
    echo "     nginx retried $(grep -c 'upstream=[^ ]*, ' "$T/nginx/access.log" || true) request(s) on another replica so far"
}
run_loop_kill KILL 2 1000 0
run_loop_kill TERM 3 2000 20
r=$(get "$PROXY/v1/scenes/3000?map=$MAP1" "$T/last")
check "one replica left: the proxy still serves ($r)" [ "${r%% *}" = 200 ]

hits=$(grep -c 'cache=HIT' "$T/nginx/access.log" || true)
misses=$(grep -c 'cache=MISS' "$T/nginx/access.log" || true)
log "nginx access log: $hits HIT, $misses MISS"
if [ "$FAILS" -ne 0 ]; then
    echo "---- nginx error log"; tail -20 "$T/nginx/error.log"
    for n in 1 2 3 4; do echo "---- replica $n log"; tail -10 "$T/r$n/log" 2>/dev/null; done
    echo "$FAILS check(s) failed"
    exit 1
fi
echo "all checks passed"
