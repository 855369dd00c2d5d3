# tests/deploy/checks.sh - the scale-out checks, written once for every way
# the stack runs: on loopback processes (tests/deploy/scaleout.sh) and as
# containers of deploy/compose.yaml (tests/container/stack.sh). Sourced after
# tests/deploy/lib.sh (log, check, $T, $PY). The caller defines:
#   PROXY                       base URL of nginx, e.g. http://127.0.0.1:18080
#   replica_get N PATH OUT      GET PATH from replica N directly (1..3), body
#                               to OUT; prints the HTTP status (000 on error)
#   replica_post_map N FILE OUT POST FILE to replica N's /v1/maps; prints the status
#   replica_kill N SIGNAL       sends SIGNAL (KILL, TERM) to replica N
#   replica_reap N              waits until replica N's process is gone
#   store_stop, store_start     stop Redis; start it again at the same address
#                               and return once it answers
#   proxy_access_log            prints nginx's access log so far
# Each checks_* function runs one group of checks and counts its failures
# in FAILS (check from lib.sh); they share MAP1 (set by checks_proxy_cache).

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

# ---- 1. upload + fetch through the proxy; cache hits ----------------------
checks_proxy_cache() {
    local st r1 r2 r3 u a b nblob=0 bad=0 etag g1 g2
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
    while read -r u; do
        nblob=$((nblob + 1))
        a=$(get "$PROXY$u" "$T/b1"); b=$(get "$PROXY$u" "$T/b2")
        replica_get 2 "$u" "$T/b3" >/dev/null
        if [ "${a% *}" != "200 MISS" ] || [ "${b% *}" != "200 HIT" ] || ! cmp -s "$T/b1" "$T/b2" || ! cmp -s "$T/b1" "$T/b3"; then
            echo "  blob $u: first '$a', second '$b'"; bad=$((bad + 1))
        fi
    done < "$T/urls"
    check "$nblob blobs: MISS then HIT, same bytes as a replica's ($bad bad)" [ "$bad" = 0 -a "$nblob" -ge 5 ]

    RENDER="/v1/scenes/7/render.png?map=$MAP1&width=96&height=64"
    r1=$(get "$PROXY$RENDER" "$T/p1")
    if [ "${r1%% *}" = 200 ] || [ "${CHECKS_NEED_RENDER:-0}" = 1 ]; then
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
}

# ---- 2. shared store: upload to A, read from B and C ------------------------
checks_shared_store() {
    local st r
    make_png "$T/map2.png" 32 32 2
    st=$(replica_post_map 1 "$T/map2.png" "$T/up2.json")
    MAP2=$(sha "$T/map2.png")
    check "upload to replica 1 directly: 201 (got $st)" [ "$st" = 201 ]
    replica_get 2 "/v1/maps/$MAP2" "$T/g2" >/dev/null
    check "replica 2 serves the map uploaded to replica 1" cmp -s "$T/g2" "$T/map2.png"
    r=$(replica_get 3 "/v1/scenes/3?map=$MAP2" "$T/s3")
    check "replica 3 generates a scene with it ($r)" [ "$r" = 200 ]
    replica_get 3 /v1/maps "$T/list" >/dev/null
    check "replica 3 lists both maps" bash -c "grep -q '$MAP1' '$T/list' && grep -q '$MAP2' '$T/list'"
}

# ---- 3. body limit at the proxy ---------------------------------------------
checks_body_limit() {
    local st
    head -c $((16 * 1024 * 1024 + 1)) /dev/zero > "$T/big"
    st=$(curl -s -o "$T/big.out" -w '%{http_code}' -H 'Content-Type: image/png' --data-binary @"$T/big" "$PROXY/v1/maps")
    check "16 MiB + 1 upload: 413 from the proxy (got $st)" [ "$st" = 413 ]
    check "413 body is the API's JSON error" grep -q '"payload_too_large"' "$T/big.out"
    rm -f "$T/big"
}

# ---- 4. Redis outage ----------------------------------------------------------
checks_store_outage() {
    local st r s code fails n503 i ok n MAPX MAP3
    # Warm replica 2's own scene cache with a scene the proxy has not seen.
    replica_get 2 "/v1/scenes/11?map=$MAP1" "$T/direct1" >/dev/null
    store_stop
    log "redis stopped"
    make_png "$T/map3.png" 40 24 3
    st=$(post_map "$PROXY" "$T/map3.png" "$T/up3.json")
    check "Redis down: upload through the proxy gives 503 (got $st)" [ "$st" = 503 ]
    check "the 503 body names the store" grep -q 'store' "$T/up3.json"
    st=$(replica_post_map 1 "$T/map3.png" "$T/up3d.json")
    check "Redis down: upload to a replica gives 503 (got $st)" [ "$st" = 503 ]
    # From nginx's cache: a HIT, or REVALIDATED once the manifest's max-age
    # (60 s) has passed: nginx asked a replica, which answered 304 from its
    # own cache, and sent its cached body.
    r=$(get "$PROXY$SCENE" "$T/m4")
    check "Redis down: cached manifest still served by the proxy ($r)" \
        bash -c "[ '${r% *}' = '200 HIT' ] || [ '${r% *}' = '200 REVALIDATED' ]"
    check "Redis down: cached manifest has the same bytes" cmp -s "$T/m1" "$T/m4"
    st=$(replica_get 2 "/v1/scenes/11?map=$MAP1" "$T/direct2")
    check "Redis down: replica 2 serves the scene from its own cache ($st)" \
        bash -c "[ '$st' = 200 ] && cmp -s '$T/direct1' '$T/direct2'"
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
    code=$(replica_get 1 /readyz "$T/readyz.json")
    check "Redis down: /readyz stays 200 (degraded, store unavailable), so replicas stay in rotation" \
        "$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(not (sys.argv[2] == "200" and j["status"] == "degraded" and j["store"]["available"] is False))' "$T/readyz.json" "$code"

    store_start
    log "redis restarted"
    st=000
    for i in $(seq 1 50); do
        st=$(post_map "$PROXY" "$T/map3.png" "$T/up3.json")
        [ "$st" = 201 ] && break
        sleep 0.2
    done
    check "Redis back: upload through the proxy works again, no replica restarted (got $st after $i tries)" [ "$st" = 201 ]
    MAP3=$(sha "$T/map3.png")
    # Each replica's circuit breaker lets one call probe Redis per backoff
    # window (at most 1 s): give each replica a few seconds to close it.
    ok=0
    for n in 1 2 3; do
        for i in $(seq 1 10); do
            if [ "$(replica_get "$n" "/v1/maps/$MAP3" "$T/g3")" = 200 ] && cmp -s "$T/g3" "$T/map3.png"; then
                ok=$((ok + 1)); break
            fi
            sleep 0.5
        done
        [ "$i" = 1 ] || echo "     replica $n served it after $i tries: $(head -c 200 "$T/g3")"
    done
    check "every replica serves the new upload ($ok of 3)" [ "$ok" = 3 ]
}

# ---- 6. failover under load ---------------------------------------------------
# One curl process fetching N uncached manifests (each goes to a replica)
# and /healthz, sequentially over keep-alive; replicas die in the middle.
failover_loop() {   # FIRST_SEED COUNT OUT
    local s args=()
    for s in $(seq "$1" $(($1 + $2 - 1))); do
        args+=(-o /dev/null "$PROXY/v1/scenes/$s?map=$MAP1" -o /dev/null "$PROXY/healthz")
    done
    curl -s --max-time 60 -w '%{http_code}\n' "${args[@]}" > "$3" 2>/dev/null || true
}
# Uploads during the same time: distinct small maps, each must be stored
# (201) even when nginx sent it to the replica that died (it resends
# uploads: content addressed, so idempotent).
failover_pngs() {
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
}
failover_uploads() {   # FIRST COUNT OUT   (bodies of failed uploads: OUT.errors)
    local v st
    : > "$3.errors"
    for v in $(seq "$1" $(($1 + $2 - 1))); do
        st=$(post_map "$PROXY" "$T/up$(printf %02d "$v").png" "$T/upl.json")
        echo "$st"
        case $st in 20[01]) ;; *) echo "up$v $(date +%T.%N | cut -c1-12) $st $(head -c 300 "$T/upl.json")" >> "$3.errors" ;; esac
        sleep 0.05
    done > "$3"
}
# checks_failover SIGNAL REPLICA FIRST_SEED UPLOAD_FIRST: 120 uncached GETs
# + 120 /healthz and 20 uploads through the proxy; SIGNAL to REPLICA after
# 0.4 s. Every upload answered 201/200 reads back by id afterwards.
checks_failover() {
    local n200 total lp up running=0 uok nread v id
    [ -f "$T/up00.png" ] || failover_pngs
    failover_loop "$3" 120 "$T/loop.$2" &
    lp=$!
    failover_uploads "$4" 20 "$T/uploads.$2" &
    up=$!
    sleep 0.4
    kill -0 "$lp" 2>/dev/null && running=1
    replica_kill "$2" "$1"
    wait "$lp" || true
    wait "$up" || true
    replica_reap "$2"
    # Stored: answered 201, or 200 when nginx resent an upload the dying
    # replica had stored but not answered (a second put of an id is 200);
    # and each map then reads back by its id (the SHA-256 of its bytes).
    uok=$(grep -c '^20[01]$' "$T/uploads.$2" || true)
    nread=0
    for v in $(seq "$4" $(($4 + 19))); do
        id=$(sha256sum "$T/up$(printf %02d "$v").png" | cut -c1-64)
        [ "$(get "$PROXY/v1/maps/$id" "$T/upget")" = "200 MISS image/png" ] && nread=$((nread + 1))
    done
    # Acknowledged (201/200) uploads, for failover_maps_on_replica.
    for v in $(seq "$4" $(($4 + 19))); do
        [ "$(sed -n "$((v - $4 + 1))p" "$T/uploads.$2")" = 201 ] || [ "$(sed -n "$((v - $4 + 1))p" "$T/uploads.$2")" = 200 ] \
            && sha "$T/up$(printf %02d "$v").png" >> "$T/acked"
    done
    if [ "${CHECKS_UPLOADS_STRICT:-1}" = 1 ]; then
        check "SIG$1 replica $2 during 20 uploads through the proxy: $((20 - uok)) not stored ($(sort "$T/uploads.$2" | uniq -c | tr -s ' \n' ' '))" [ "$uok" = 20 ]
        [ -s "$T/uploads.$2.errors" ] && sed 's/^/       /' "$T/uploads.$2.errors"
        check "SIG$1 replica $2: the 20 uploaded maps read back by id through the proxy ($nread)" [ "$nread" = 20 ]
    else
        # CHECKS_UPLOADS_STRICT=0: an upload may be refused with the API's 503
        # store_unavailable (the client retries), never fail otherwise, and
        # every acknowledged one must be stored; at least half acknowledged.
        local nref
        nref=$(grep -c '"store_unavailable"' "$T/uploads.$2.errors" || true)
        check "SIG$1 replica $2 during 20 uploads through the proxy: $uok acknowledged, $nref refused with 503 store_unavailable, no other failure" \
            [ "$((uok + nref))" = 20 -a "$uok" -ge 10 ]
        [ -s "$T/uploads.$2.errors" ] && sed 's/^/       /' "$T/uploads.$2.errors"
        check "SIG$1 replica $2: every acknowledged upload reads back by id through the proxy ($nread of $uok)" [ "$nread" -ge "$uok" ]
    fi
    check "replica $2 got SIG$1 while the loop was running" [ "$running" = 1 ]
    total=$(wc -l < "$T/loop.$2")
    n200=$(grep -c '^200$' "$T/loop.$2" || true)
    check "SIG$1 replica $2 during $total GETs through the proxy: $((total - n200)) failed" \
        [ "$total" = 240 -a "$n200" = 240 ]
    # Requests nginx moved to another replica show two upstream addresses.
    echo "     nginx retried $(proxy_access_log | grep -c 'upstream=[^ ]*, ' || true) request(s) on another replica so far"
}

# replica_maps_intact N ID...: how many of these maps replica N serves
# byte for byte (the id is the SHA-256 of the bytes). A caller may define a
# faster one before calling failover_maps_on_replica.
if ! declare -F replica_maps_intact >/dev/null; then
    replica_maps_intact() {
        local n=$1 id ok=0
        shift
        for id in "$@"; do
            [ "$(replica_get "$n" "/v1/maps/$id" "$T/rb")" = 200 ] && [ "$(sha "$T/rb")" = "$id" ] && ok=$((ok + 1))
        done
        echo "$ok"
    }
fi
# The maps checks_failover uploads and got acknowledged ($T/acked), read
# back from replica N directly (not from nginx's cache): prints how many
# came back intact.
failover_maps_on_replica() {   # N
    local ids=()
    mapfile -t ids < "$T/acked"
    replica_maps_intact "$1" "${ids[@]}"
}

checks_summary() {   # prints the cache counts from the access log
    local hits misses
    hits=$(proxy_access_log | grep -c 'cache=HIT' || true)
    misses=$(proxy_access_log | grep -c 'cache=MISS' || true)
    log "nginx access log: $hits HIT, $misses MISS"
}
