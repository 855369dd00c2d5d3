#!/usr/bin/env bash
# World tiles through the real server (docs/api.md, "Worlds"): manifest
# fields and URLs, blobs equal to the generator's golden digests
# (tests/golden/world_digests.txt), heights bit-equal along the shared
# edges of neighbouring tiles and between levels (read through the HTTP
# blobs), instances inside their tile, ETag/304, Cache-Control, gzip,
# HEAD, CORS, and bad input as 4xx JSON errors. Then tiles under the
# generation admission (docs/api.md, "Worlds", Generation): with
# --gen-workers 1 --gen-queue 2 a burst of new tiles gets 503
# generation_queue_full with Retry-After while /healthz answers, a tile over
# --max-scene-cost is 422, and one tile asked for concurrently is generated
# once. No rendering (the world render.png is tests/render/world_endpoint.sh).
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"

start_server --render-backend none --threads 4 --cache-mb 128 || exit 1
W=/v1/worlds/13/tiles

# ---- the manifest
req GET "$W/0/0/0"
expect_code 200 "tile manifest"
expect_header Content-Type '^application/json' "tile manifest type"
expect_header Cache-Control '^public, max-age=60$' "default inputs revalidate"
expect_header Access-Control-Allow-Origin '^\*$' "tile manifest CORS"
METAG=$(header ETag)
check "tile manifest strong ETag" [ "${METAG:0:1}" = '"' ]
cp "$BODY" "$TEST_TMP/m000.json"
python3 - "$BODY" "$(dirname "$0")/../golden/world_digests.txt" <<'PY' && pass || fail "tile manifest fields"
import json, sys
m = json.load(open(sys.argv[1]))
# the versions the golden tiles were made with (tests/golden/world_digests.txt's first line)
gen, world = open(sys.argv[2]).readline().split()[1:3]
assert m["generator"] == gen and m["world"] == world, (m["generator"], m["world"], gen, world)
assert (m["seed"], m["map"], m["recipe"]) == (13, "default", "default")
assert (m["level"], m["tx"], m["ty"]) == (0, 0, 0)
assert m["tile_size"] == 15 and m["extent"] == [15, 15]
assert m["origin"] == [0, 0] and m["origin_tile"] == [0, 0]
assert m["layout"] == "vertex" and m["spacing"] == 15 / 256
for g in ("height", "variant", "leaf_layer"):
    assert m["grids"][g]["width"] == 257 and m["grids"][g]["height"] == 257, g
    assert m["grids"][g]["bytes"] == 257 * 257 * 4
    assert m["grids"][g]["url"] == "/v1/worlds/13/tiles/0/0/0/%s.f32?map=default&recipe=default" % g
assert m["height_png"]["url"].startswith("/v1/worlds/13/tiles/0/0/0/height.png?")
kinds = {f["kind"]: f for f in m["foliage"]}
assert set(kinds) == {"sapling", "bush", "shrub", "tree"}
for k, f in kinds.items():
    assert f["url"] == "/v1/worlds/13/tiles/0/0/0/instances/%s.bin?map=default&recipe=default" % k
    assert isinstance(f["max_level"], int) and f["stride"] == 64
assert kinds["tree"]["max_level"] >= 2 and kinds["bush"]["max_level"] == 0
assert "camera" not in m
PY
req GET "$W/2/-1000000/3"
expect_code 200 "far tile manifest"
python3 - "$BODY" <<'PY' && pass || fail "far tile: origin, origin_tile, extent, spacing"
import json, sys
m = json.load(open(sys.argv[1]))
assert (m["level"], m["tx"], m["ty"]) == (2, -1000000, 3)
assert m["origin_tile"] == [-4000000, 12] and m["origin"] == [-60000000, 180], m["origin"]
assert m["extent"] == [60, 60] and m["spacing"] == 60 / 256
assert m["grids"]["height"]["url"].startswith("/v1/worlds/13/tiles/2/-1000000/3/height.f32?")
PY
# every url the manifest lists answers 200
python3 -c "
import json
def walk(x):
    if isinstance(x, dict):
        for k, v in x.items():
            if k == 'url': print(v)
            else: walk(v)
    elif isinstance(x, list):
        for v in x: walk(v)
walk(json.load(open('$TEST_TMP/m000.json')))" > "$TEST_TMP/urls"
check "manifest lists 8 urls" [ "$(wc -l < "$TEST_TMP/urls")" = 8 ]
while read -r u; do
    c=$(curl -s -o /dev/null -w '%{http_code}' "$URL$u")
    check "manifest url $u answers 200" [ "$c" = 200 ]
done < "$TEST_TMP/urls"

# ---- blobs = the generator's output (the golden digests of the same tiles)
fetch() {   # fetch LEVEL TX TY NAME OUT [query]
    curl -s -o "$5" -w '%{http_code}' "$URL$W/$1/$2/$3/$4${6:-}"
}
# digest_is CODE FILE SHA [BYTES]: a 200 whose body has that SHA-256 (and length)
digest_is() {
    [ "$1" = 200 ] && [ -n "$3" ] && [ "$(sha256sum < "$2" | cut -c1-64)" = "$3" ] &&
        { [ -z "${4:-}" ] || [ "$(stat -c %s "$2")" = "$4" ]; }
}
for t in 0/0/0 0/-1/-1 1/0/0 3/-2/1; do
    IFS=/ read -r L X Y <<< "$t"
    for b in height variant leaf_layer; do
        c=$(fetch "$L" "$X" "$Y" "$b.f32" "$TEST_TMP/blob")
        want=$(awk -v t="$t" -v b="$b" '$1 == 13 && $2 == "default" && $3 == "default" && $4 == t && $5 == b { print $7 }' \
               "$SRC/tests/golden/world_digests.txt")
        check "$t $b.f32: 200 and the golden digest" digest_is "$c" "$TEST_TMP/blob" "$want" 264196
    done
    for k in sapling bush shrub tree; do
        c=$(fetch "$L" "$X" "$Y" "instances/$k.bin" "$TEST_TMP/blob")
        read -r cnt want < <(awk -v t="$t" -v b="instances.$k" \
            '$1 == 13 && $2 == "default" && $3 == "default" && $4 == t && $5 == b { print $6, $7 }' \
            "$SRC/tests/golden/world_digests.txt")
        check "$t instances/$k.bin: count $cnt and the golden digest" \
            digest_is "$c" "$TEST_TMP/blob" "$want" $((cnt * 64))
    done
done
# the int32 corner at level 4 and a level-8 tile far away
for t in "4294967295 4/-2147483648/2147483647" "99 8/123456/-654321"; do
    read -r S T <<< "$t"
    c=$(curl -s -o "$TEST_TMP/blob" -w '%{http_code}' "$URL/v1/worlds/$S/tiles/$T/height.f32")
    want=$(awk -v s="$S" -v t="$T" '$1 == s && $2 == "default" && $3 == "default" && $4 == t && $5 == "height" { print $7 }' \
           "$SRC/tests/golden/world_digests.txt")
    check "seed $S tile $T height.f32 = golden" digest_is "$c" "$TEST_TMP/blob" "$want" 264196
done

# ---- seams: shared edges bit-equal between neighbours and between levels,
# read through the HTTP blobs, at the origin and far away
for base in "0 0" "1000000 -1000000"; do
    read -r BX BY <<< "$base"
    for dy in 0 1; do for dx in 0 1; do
        fetch 0 $((BX + dx)) $((BY + dy)) height.f32 "$TEST_TMP/h0_${dx}_${dy}.f32" > /dev/null
    done; done
    fetch 1 $((BX / 2)) $((BY / 2)) height.f32 "$TEST_TMP/h1.f32" > /dev/null
    for k in sapling bush shrub tree; do
        fetch 0 "$BX" "$BY" "instances/$k.bin" "$TEST_TMP/i_$k.bin" > /dev/null
    done
    python3 - "$TEST_TMP" <<'PY' && pass || fail "tiles around ($BX, $BY): seams bit-equal, levels meet, instances inside"
import struct, sys, os
d = sys.argv[1]
N = 257
def grid(name):
    raw = open(os.path.join(d, name), "rb").read()
    assert len(raw) == N * N * 4, (name, len(raw))
    return [raw[i * 4:i * 4 + 4] for i in range(N * N)]   # raw bytes: bit-equality
g = {(x, y): grid("h0_%d_%d.f32" % (x, y)) for x in (0, 1) for y in (0, 1)}
at = lambda a, i, j: a[j * N + i]
for j in range(N):   # right edge of (0,y) = left edge of (1,y)
    for y in (0, 1):
        assert at(g[(0, y)], N - 1, j) == at(g[(1, y)], 0, j), ("x seam", y, j)
for i in range(N):   # top edge of (x,0) = bottom edge of (x,1)
    for x in (0, 1):
        assert at(g[(x, 0)], i, N - 1) == at(g[(x, 1)], i, 0), ("y seam", x, i)
# the level-1 tile over these four: every other level-0 sample, bit for bit
h1 = grid("h1.f32")
for j in range(N):
    for i in range(N):
        x, y = (i * 2) // 256, (j * 2) // 256
        li, lj = i * 2 - x * 256, j * 2 - y * 256
        if x > 1: x, li = 1, 256
        if y > 1: y, lj = 1, 256
        assert at(h1, i, j) == at(g[(x, y)], li, lj), ("levels", i, j)
# instances: positions relative to the corner, inside [0, 15)
for k in ("sapling", "bush", "shrub", "tree"):
    raw = open(os.path.join(d, "i_%s.bin" % k), "rb").read()
    assert len(raw) % 64 == 0
    for o in range(0, len(raw), 64):
        m = struct.unpack("<16f", raw[o:o + 64])
        assert 0 <= m[12] < 15 and 0 <= m[13] < 15, (k, m[12], m[13])
PY
done

# ---- ETag / If-None-Match / caching / gzip / HEAD / CORS
req GET "$W/0/0/0/height.f32"
BETAG=$(header ETag)
req GET "$W/0/0/0/height.f32" -H "If-None-Match: $BETAG"
expect_code 304 "tile blob If-None-Match"
check "304 has no body" [ ! -s "$BODY" ]
expect_header ETag "^$BETAG\$" "304 carries the ETag"
req GET "$W/0/0/0" -H "If-None-Match: $METAG"
expect_code 304 "tile manifest If-None-Match"
req GET "$W/0/0/0/height.f32" -H 'If-None-Match: "other"'
expect_code 200 "If-None-Match mismatch"
for other in "$W/0/1/0/height.f32" "$W/1/0/0/height.f32" "/v1/worlds/14/tiles/0/0/0/height.f32" \
             "$W/0/0/0/variant.f32" "/v1/scenes/13/height.f32"; do
    req GET "$other"
    check "$other: another ETag" [ "$(header ETag)" != "$BETAG" ]
done
MAPID=$(sha256sum "$SRC/assets/default-map.png" | cut -c1-64)
RECID=$(curl -s -X POST --data-binary '{}' "$URL/v1/recipes" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
check "recipe id is 64 hex" [ "${#RECID}" = 64 ]
req GET "$W/0/0/0/height.f32?map=$MAPID&recipe=$RECID"
expect_code 200 "content-addressed tile blob"
expect_header Cache-Control '^public, max-age=31536000, immutable$' "content-addressed tile blob is immutable"
cp "$BODY" "$TEST_TMP/hid.f32"
fetch 0 0 0 height.f32 "$TEST_TMP/h000.f32" > /dev/null
check "content-addressed = default" cmp -s "$TEST_TMP/hid.f32" "$TEST_TMP/h000.f32"
check "content-addressed ETag = default ETag (ids resolved)" [ "$(header ETag)" = "$BETAG" ]
req GET "$W/0/0/0?map=$MAPID&recipe=$RECID"
check "its urls carry the ids" grep -q "map=$MAPID&recipe=$RECID" "$BODY"
req GET "$W/0/0/0/height.f32" -H 'Accept-Encoding: gzip'
expect_header Content-Encoding '^gzip$' "gzip tile blob"
expect_header Vary 'Accept-Encoding' "gzip tile blob Vary"
check "gzip tile blob decodes to the bytes" sh -c "gzip -dc < '$BODY' | cmp -s - '$TEST_TMP/h000.f32'"
req GET "$W/0/0/0/height.png" -H 'Accept-Encoding: gzip'
expect_header Content-Type '^image/png$' "tile height.png type"
expect_no_header Content-Encoding "tile PNG is not gzipped again"
head_req "$W/0/0/0/height.f32"
expect_code 200 "HEAD tile blob"
expect_header Content-Length '^264196$' "HEAD Content-Length = 257^2 * 4"
req OPTIONS "$W/0/0/0" -H 'Origin: http://example.com' -H 'Access-Control-Request-Method: GET'
expect_code 204 "tile preflight"
expect_header Access-Control-Allow-Methods 'GET' "tile preflight methods"
req OPTIONS "/v1/worlds/13/render.png" -H 'Origin: http://example.com'
expect_code 204 "world render preflight"
req POST "$W/0/0/0"
expect_error 405 "POST a tile"
expect_header Allow 'GET' "405 Allow"

# ---- bad input: 4xx JSON errors
for bad in 9 -1 01 +1 1.0 " 1" 99999999999999999999 abc; do
    enc=$(python3 -c 'import sys,urllib.parse; print(urllib.parse.quote(sys.argv[1], safe=""))' "$bad")
    req GET "$W/$enc/0/0"
    expect_error 400 "level '$bad'"
    check "level '$bad': bad_tile" grep -q '"bad_tile"' "$BODY"
done
req GET "$W/9/0/0"
check "level 9: message names the range" grep -q 'level: expected an integer in \[0, 8\], got 9' "$BODY"
for bad in 2147483648 -2147483649 -0 007 1e3 9223372036854775808; do
    req GET "$W/0/$bad/0"
    expect_error 400 "tx '$bad'"
    req GET "$W/0/0/$bad/height.f32"
    expect_error 400 "ty '$bad' (blob)"
done
req GET "$W/0/2147483648/0"
check "tx out of int32: message names the range" grep -q 'tx: expected an integer in \[-2147483648, 2147483647\], got 2147483648' "$BODY"
req GET "$W/0/-2147483648/2147483647"
expect_code 200 "the int32 corners are tiles"
req GET "/v1/worlds/-1/tiles/0/0/0"
expect_error 400 "bad seed"
req GET "/v1/worlds/4294967296/tiles/0/0/0"
expect_error 400 "seed over 2^32"
req GET "$W/0/0/0?foo=1"
expect_error 400 "unknown query key"
check "unknown_parameter" grep -q unknown_parameter "$BODY"
req GET "$W/0/0/0/height.f32?map="
expect_error 400 "empty map="
req GET "$W/0/0/0?map=$(printf 'a%.0s' $(seq 64))"
expect_error 404 "unknown map"
req GET "$W/0/0/0?recipe=nothex"
expect_error 404 "malformed recipe id"
req GET "$W/0/0/0/instances/fern.bin"
expect_error 404 "unknown kind"
check "unknown_kind" grep -q unknown_kind "$BODY"
req GET "$W/0/0/0/nothing.f32"
expect_error 404 "unknown part"
req GET "$W/0/0"
expect_error 404 "tile path too short"
req GET "$W/0/0/0/"
expect_error 404 "trailing slash"
NSQ=$(curl -s -X POST --data-binary '{"extent":[15,20]}' "$URL/v1/recipes" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
req GET "$W/0/0/0?recipe=$NSQ"
expect_error 422 "a recipe that cannot make a world"
check "invalid_recipe names the extent" sh -c "grep -q invalid_recipe '$BODY' && grep -q extent '$BODY'"
req GET "/v1/scenes/13?recipe=$NSQ"
expect_code 200 "the same recipe still makes a scene"
# the world render without a render backend: parameters first (400), then 503
req GET "/v1/worlds/13/render.png?view=0"
expect_error 400 "view 0"
req GET "/v1/worlds/13/render.png?lod=5000"
expect_error 400 "lod 5000"
req GET "/v1/worlds/13/render.png?eye=1,1,1&target=1,1,0"
expect_error 400 "vertical view"
req GET "/v1/worlds/13/render.png?eye=1,1&target=1,1,0"
expect_error 400 "eye with two numbers"
req GET "/v1/worlds/13/render.png?eye=2e13,0,1"
expect_error 400 "eye beyond 1e13"
req GET "/v1/worlds/13/render.png?t=1"
expect_error 400 "t is not a world render key"
req GET "/v1/worlds/13/render.png?width=64&height=64"
expect_error 503 "no render backend"
check "render_unavailable" grep -q render_unavailable "$BODY"

# ---- metrics count tile routes under their labels
req GET /metrics
check "metrics: tile route label" grep -q 'understory_http_requests_total{route="tile",status="200"}' "$BODY"
check "metrics: tile_blob route label" grep -q 'route="tile_blob"' "$BODY"
expect_healthy "after the world tests"
stop_server
check "clean shutdown" [ "$SERVER_RC" = 0 ]

# ---- tiles under the generation admission: one generation thread, a queue
# of 2, two HTTP threads, a ceiling of 240 M units: the slow recipe's
# level-0 tiles (224.6 M) pass, the same with 12 detail octaves (249.7 M)
# do not
SERVER_DATA=
start_server --render-backend none --threads 2 --gen-workers 1 --gen-queue 2 --max-scene-cost 240 || exit 1
metric() {   # metric NAME -> its value in /metrics (0 when absent)
    curl -s "$URL/metrics" | sed -n "s/^$1 \([0-9]*\)\$/\1/p" | grep . || echo 0
}
# tiles of 2047 cells a side (the most a world allows) take a while each
# (thinning kept near the default levels: min_samples scaled with the grid)
SLOW=$(curl -s -X POST --data-binary '{"grid":[2047,2047],"world":{"lod":{"min_samples":32}}}' "$URL/v1/recipes" |
       python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
N=10
PIDS=()
for i in $(seq 1 $N); do
    curl -s -o "$TEST_TMP/b$i.json" -D "$TEST_TMP/b$i.h" -w '%{http_code} %{time_total}\n' \
        "$URL/v1/worlds/21/tiles/0/$i/0/height.f32?recipe=$SLOW" > "$TEST_TMP/b$i.code" &
    PIDS+=($!)
done
sleep 0.1
# the HTTP threads are free while the generation thread works
HZ=""
for i in 1 2 3 4 5; do
    HZ="$HZ $(curl -s -o /dev/null -w '%{http_code}:%{time_total}' --max-time 10 "$URL/healthz")"
done
RUNNING=$(metric understory_generations_running)
wait "${PIDS[@]}"
echo "healthz during the burst (code:seconds):$HZ; generations running after them: $RUNNING"
check "/healthz answers 200 during the burst" sh -c "! echo '$HZ' | tr ' ' '\n' | grep -v '^$' | grep -qv '^200:'"
check "/healthz answered while a tile was still generating" [ "$RUNNING" -ge 1 ]
ok=0; busy=0; retry=1; other=0
for i in $(seq 1 $N); do
    c=$(cut -d' ' -f1 "$TEST_TMP/b$i.code")
    if [ "$c" = 200 ]; then ok=$((ok + 1))
    elif [ "$c" = 503 ]; then
        busy=$((busy + 1))
        grep -q generation_queue_full "$TEST_TMP/b$i.json" || other=$((other + 1))
        grep -qi '^Retry-After: [0-9]' "$TEST_TMP/b$i.h" || retry=0
    else other=$((other + 1)); fi
done
echo "burst of $N new tiles: $ok made, $busy refused with 503"
check "some tiles of the burst made ($ok)" [ "$ok" -ge 2 ]
check "some tiles of the burst refused 503 ($busy)" [ "$busy" -ge 1 ]
check "every refusal is generation_queue_full, nothing else ($other)" [ "$other" = 0 ]
check "every 503 has Retry-After" [ "$retry" = 1 ]
check "metrics: tile refusals counted" [ "$(metric understory_tile_generation_rejected_total)" = "$busy" ]
check "metrics: tiles made counted" [ "$(metric understory_tile_generations_total)" = "$ok" ]
check "metrics: no scene counted" [ "$(metric understory_scene_generations_total)" = 0 ]
# one tile asked for by 6 requests at once: one generation, six answers
BEFORE=$(metric understory_tile_generations_total)
PIDS=()
for i in 1 2 3 4 5 6; do
    curl -s -o "$TEST_TMP/s$i.bin" -w '%{http_code}\n' "$URL/v1/worlds/21/tiles/0/5/5/height.f32?recipe=$SLOW" > "$TEST_TMP/s$i.code" &
    PIDS+=($!)
done
wait "${PIDS[@]}"
same=1
for i in 1 2 3 4 5 6; do
    [ "$(cat "$TEST_TMP/s$i.code")" = 200 ] && cmp -s "$TEST_TMP/s1.bin" "$TEST_TMP/s$i.bin" || same=0
done
check "one tile, 6 concurrent requests: all 200, same bytes" [ "$same" = 1 ]
check "one tile, 6 concurrent requests: generated once" [ "$(metric understory_tile_generations_total)" = $((BEFORE + 1)) ]
# over the ceiling: refused before anything runs
HUGE=$(curl -s -X POST --data-binary '{"grid":[2047,2047],"height":{"detail":{"noise":{"octaves":12}}},"world":{"lod":{"min_samples":32}}}' "$URL/v1/recipes" |
       python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
BEFORE=$(metric understory_tile_generations_total)
req GET "/v1/worlds/21/tiles/0/0/0?recipe=$HUGE"
expect_error 422 "a tile over --max-scene-cost"
check "422 is scene_too_costly naming the level and the ceiling" sh -c \
    "grep -q scene_too_costly '$BODY' && grep -q 'level-0 tile' '$BODY' && grep -q '240.0 M' '$BODY'"
check "metrics: the 422 counted" [ "$(metric understory_tile_generation_refused_total)" = 1 ]
check "nothing generated for the 422" [ "$(metric understory_tile_generations_total)" = "$BEFORE" ]
req GET "/v1/worlds/21/tiles/0/0/0/height.f32?recipe=$SLOW"
expect_code 200 "a tile of the slow recipe once the queue is free"
expect_healthy "after the admission tests"
stop_server
check "clean shutdown after the admission tests" [ "$SERVER_RC" = 0 ]
finish
