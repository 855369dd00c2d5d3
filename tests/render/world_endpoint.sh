#!/usr/bin/env bash
# tests/render/world_endpoint.sh - GET /v1/worlds/{seed}/render.png against
# the real server: a PNG of the requested size, sky at the top and ground
# below the horizon (no sky through cracks), continuous across a tile edge,
# the same picture kind at tile (1000000, -1000000), cached (same bytes,
# ETag, 304), parameters changing the ETag, an uploaded map renders, and
# the 400 / 422 paths; then under the generation admission (one generation
# thread, a queue of 2): a world render whose new tiles find the queue full
# is 503 generation_queue_full with Retry-After, one whose tiles are over
# --max-scene-cost is 422, and the tiles a render made are the tile routes'
# cache entries. Small images: llvmpipe is slow.
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/../lib/server.sh"
. "$HERE/../http/common.sh"

start_server --threads 4 --render-threads 1 --gen-threads 2 || exit 1
wait_readyz 120 || fail "readyz never 200"
req GET /readyz
if [ "$(json 'j["render"]["available"]')" != true ]; then
    echo "no render backend here: $(cat "$BODY")"
    stop_server
    exit 77
fi

# look(FILE, WHAT...): image checks in python; prints the figures
look() {
    /usr/bin/python3 - "$@" <<'PY'
import sys
from PIL import Image
path, checks = sys.argv[1], sys.argv[2:]
im = Image.open(path).convert("RGB")
w, h = im.size
px = im.load()
sky = lambda p: all(abs(a - b) <= 6 for a, b in zip(p, (186, 219, 222)))
def sky_share(y0, y1):
    n = sum(sky(px[x, y]) for y in range(y0, y1) for x in range(w))
    return n / float(w * (y1 - y0))
ok = True
for c in checks:
    if c == "sky-top":          # most of the top rows are sky (trunks may cross it)
        v = sky_share(0, max(1, h // 20)); good = v > 0.3
    elif c == "ground-below":   # no sky at all in the lower half: no cracks, no holes
        v = sky_share(h // 2, h); good = v == 0.0
    elif c == "edge":           # the columns either side of the centre (a tile edge) step no more than elsewhere
        def step(c0):
            return sum(abs(a - b) for y in range(h // 2, h) for a, b in zip(px[c0, y], px[c0 + 1, y])) / (3.0 * (h - h // 2))
        steps = [step(c0) for c0 in range(w - 1)]
        typical = sum(steps) / len(steps)
        v = max(steps[w // 2 - 2:w // 2 + 1]); good = v < 2.5 * typical + 4.0
        v = "%.1f (typical %.1f)" % (v, typical)
    else:
        raise SystemExit("unknown check " + c)
    print("  %s %s: %s" % (path.split("/")[-1], c, v))
    ok = ok and good
sys.exit(0 if ok else 1)
PY
}
png_size() {
    python3 - "$1" <<'PY'
import struct, sys
d = open(sys.argv[1], 'rb').read()
if d[:8] == b'\x89PNG\r\n\x1a\n' and d[12:16] == b'IHDR':
    print(*struct.unpack('>II', d[16:24]))
PY
}

R=/v1/worlds/13/render.png
Q="width=192&height=108&view=150&lod=20"
req GET "$R?$Q&eye=7,2,2.5&target=7,40,0.5"
expect_code 200 "world render"
expect_header Content-Type '^image/png' "world render type"
expect_header X-Render-Ms '^[0-9.]+$' "world render time"
check "world render: 192x108" [ "$(png_size "$BODY")" = "192 108" ]
cp "$BODY" "$TEST_TMP/w1.png"
ETAG=$(header ETag)
MS=$(header X-Render-Ms)
check "origin: sky on top, ground below" look "$TEST_TMP/w1.png" sky-top ground-below
req GET "$R?$Q&eye=7,2,2.5&target=7,40,0.5" -H "If-None-Match: $ETAG"
expect_code 304 "world render If-None-Match"
req GET "$R?$Q&eye=7,2,2.5&target=7,40,0.5"
check "cached: same bytes" cmp -s "$BODY" "$TEST_TMP/w1.png"
check "cached: not rendered again" [ "$(header X-Render-Ms)" = "$MS" ]
req GET "$R?$Q&eye=7.0,2,2.50&target=7,40.0,0.5&fov=65"
check "explicit defaults, other spelling: same ETag" [ "$(header ETag)" = "$ETAG" ]
for other in "eye=7,2.5,2.5&target=7,40,0.5" "eye=7,2,2.5&target=7,40,0.5&fov=50" \
             "eye=7,2,2.5&target=7,40,0.5&lod=25"; do
    req GET "$R?$Q&$other"
    check "$other: another ETag" [ "$(header ETag)" != "$ETAG" ]
done
req GET "/v1/worlds/14/render.png?$Q&eye=7,2,2.5&target=7,40,0.5"
check "another seed: another picture" [ "$(header ETag)" != "$ETAG" ]

# along the tile edge x = 15 m: continuous; far away: the same kind of picture
req GET "$R?width=192&height=108&view=120&lod=30&eye=15,-6,2&target=15,20,0&fov=50"
expect_code 200 "render along a tile edge"
cp "$BODY" "$TEST_TMP/edge.png"
check "tile edge: continuous, no cracks" look "$TEST_TMP/edge.png" edge ground-below
req GET "$R?$Q&eye=15000007,-14999998,2.5&target=15000007,-14999960,0.5"
expect_code 200 "render at tile (1000000, -1000000)"
cp "$BODY" "$TEST_TMP/far.png"
check "tile 10^6: sky on top, ground below" look "$TEST_TMP/far.png" sky-top ground-below
check "tile 10^6: another place, another picture" sh -c "! cmp -s '$TEST_TMP/far.png' '$TEST_TMP/w1.png'"
# levels meeting near the camera (small lod): no cracks
req GET "$R?width=192&height=108&view=200&lod=6&eye=20,-4,6&target=24,18,0&fov=60"
expect_code 200 "render with levels meeting in view"
cp "$BODY" "$TEST_TMP/levels.png"
check "levels meeting: no sky below the horizon" look "$TEST_TMP/levels.png" ground-below

# an uploaded map renders differently
make_png "$TEST_TMP/half.png" 64 64 half-red
req POST /v1/maps --data-binary @"$TEST_TMP/half.png" -H 'Content-Type: image/png'
MAP=$(json 'j["id"]')
req GET "$R?$Q&eye=7,2,2.5&target=7,40,0.5&map=$MAP"
expect_code 200 "world render with an uploaded map"
check "uploaded map: another picture" sh -c "! cmp -s '$BODY' '$TEST_TMP/w1.png'"

# 400 / 404 / 422
for bad in "width=0" "height=4097" "eye=1,2" "eye=1,2,x" "target=a,b,c" "fov=0" "fov=180" "view=0" "view=10001" \
           "lod=0.5" "lod=1001" "eye=1,1,1&target=1,1,1" "eye=2,2,5&target=2,2,0" "eye=1e14,0,1" "eye=0,0,2e5" \
           "t=1" "seed=1"; do
    req GET "$R?$bad"
    expect_error 400 "world render ?$bad"
done
req GET "$R?map=0000000000000000000000000000000000000000000000000000000000000000"
expect_error 404 "unknown map"
req GET "$R?eye=1e12,0,2&target=1e12,10,0"
expect_error 422 "eye beyond the int32 tile range"
check "outside the world: says so" grep -q "outside the world" "$BODY"
req GET "$R?view=10000&lod=1000&width=64&height=64&eye=0,0,1&target=10,10,0"
expect_error 422 "a view needing too many tiles"
check "too many tiles: says how many" grep -q "tiles, more than" "$BODY"
NSQ=$(curl -s -X POST --data-binary '{"extent":[15,20]}' "$URL/v1/recipes" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
req GET "$R?recipe=$NSQ&width=32&height=32"
expect_error 422 "a recipe that cannot make a world"
expect_healthy "after bad world renders"
stop_server

SERVER_DATA=
start_server --threads 4 --render-threads 1 --gen-workers 1 --gen-queue 2 --max-scene-cost 240 || exit 1
wait_readyz 120 || fail "readyz never 200 (admission server)"
metric() {   # metric NAME -> its value in /metrics (0 when absent)
    curl -s "$URL/metrics" | sed -n "s/^$1 \([0-9]*\)\$/\1/p" | grep . || echo 0
}
# slow tiles (2047 cells a side, 224.6 M units) fill the queue
SLOW=$(curl -s -X POST --data-binary '{"grid":[2047,2047],"world":{"lod":{"min_samples":32}}}' "$URL/v1/recipes" |
       python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
PIDS=()
for i in 1 2 3 4; do
    curl -s -o /dev/null "$URL/v1/worlds/5/tiles/0/$i/9/height.f32?recipe=$SLOW" &
    PIDS+=($!)
done
sleep 0.05
req GET "$R?width=64&height=36&view=150&lod=20&eye=7,2,2.5&target=7,40,0.5"
expect_error 503 "a world render while the generation queue is full"
check "world render 503: generation_queue_full" grep -q generation_queue_full "$BODY"
expect_header Retry-After '^[0-9]+$' "world render 503: Retry-After"
wait "${PIDS[@]}"
check "metrics: the world render's refusal counted with the tiles'" [ "$(metric understory_tile_generation_rejected_total)" -ge 3 ]
# over the ceiling: 422 before anything runs
HUGE=$(curl -s -X POST --data-binary '{"grid":[2047,2047],"height":{"detail":{"noise":{"octaves":12}}},"world":{"lod":{"min_samples":32}}}' "$URL/v1/recipes" |
       python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
req GET "$R?width=64&height=36&recipe=$HUGE"
expect_error 422 "a world render whose tiles are over --max-scene-cost"
check "world render 422: scene_too_costly" grep -q scene_too_costly "$BODY"
# the queue free again: the render makes its tiles on the generation thread,
# into the cache entries the tile routes serve
BEFORE=$(metric understory_tile_generations_total)
req GET "$R?width=64&height=36&view=150&lod=20&eye=7,2,2.5&target=7,40,0.5"
expect_code 200 "a world render once the queue is free"
MADE=$(( $(metric understory_tile_generations_total) - BEFORE ))
echo "the world render generated $MADE tiles in one generation job"
check "the world render generated its tiles ($MADE)" [ "$MADE" -ge 2 ]
req GET "/v1/worlds/13/tiles/0/0/0/height.f32"
expect_code 200 "a tile the render used"
check "that tile came from the cache" [ "$(metric understory_tile_generations_total)" = $((BEFORE + MADE)) ]
expect_healthy "after the admission renders"
stop_server
finish
