#!/usr/bin/env bash
# world_http_bench.sh - world tiles through `understory serve` (label bench;
# reports, never asserts; docs/api.md "Worlds", figures in docs/generation.md
# "Performance of worlds"):
#   1. new (uncached) level-0 tiles beside new scenes, interleaved, one
#      request at a time: the request's wall time (curl-like, keep-alive
#      connection) and the server's own generation time for it (the delta of
#      understory_scene_generation_seconds_sum in /metrics), median / min /
#      max over RUNS of each, and the tile / scene ratio; then level-2 tiles;
#   2. bytes per km^2 at each level 0..8: every blob of a few tiles (plain,
#      and gzip as the page fetches them), per tile and per km^2, with the
#      page's share (no height.png).
# Usage: UNDERSTORY_BIN=build/bin/understory tests/bench/world_http_bench.sh
# Env: RUNS (15), GEN_THREADS (2: server --gen-threads).
. "$(dirname "$0")/../lib/server.sh"
command -v python3 >/dev/null || { echo "bench: python3 not installed, skipping"; exit 77; }
RUNS=${RUNS:-15}
GEN_THREADS=${GEN_THREADS:-2}
start_server --threads 2 --cache-mb 512 --render-backend none --gen-threads "$GEN_THREADS" || exit 1
python3 - "$URL" "$RUNS" "$GEN_THREADS" <<'PY'
import gzip, http.client, json, re, statistics, sys, time, urllib.parse
url, runs, gen_threads = sys.argv[1], int(sys.argv[2]), sys.argv[3]
u = urllib.parse.urlparse(url)
conn = http.client.HTTPConnection(u.hostname, u.port, timeout=120)
def get(path, headers=None):
    conn.request("GET", path, headers=headers or {})
    r = conn.getresponse()
    body = r.read()
    if r.status != 200:
        raise SystemExit("bench: GET %s: HTTP %d %s" % (path, r.status, body[:200]))
    return body, r
def gen_sum():
    m = get("/metrics")[0].decode()
    s = re.search(r"^understory_scene_generation_seconds_sum (\S+)$", m, re.M)
    c = re.search(r"^understory_scene_generation_seconds_count (\S+)$", m, re.M)
    return float(s.group(1)), int(float(c.group(1)))
def timed(path):
    s0, c0 = gen_sum()
    t0 = time.perf_counter()
    get(path)
    wall = (time.perf_counter() - t0) * 1e3
    s1, c1 = gen_sum()
    if c1 != c0 + 1:
        raise SystemExit("bench: %s generated %d things, not 1" % (path, c1 - c0))
    return wall, (s1 - s0) * 1e3
def fig(a):
    return "median %.1f / min %.1f / max %.1f ms" % (statistics.median(a), min(a), max(a))
get("/v1/scenes/1")           # warm: the default map decoded, the heap grown
get("/v1/worlds/1/tiles/0/0/0")
tile, scene, tile2 = {"wall": [], "gen": []}, {"wall": [], "gen": []}, {"wall": [], "gen": []}
for i in range(runs):
    w, g = timed("/v1/worlds/13/tiles/0/%d/%d" % (i, -i))
    tile["wall"].append(w); tile["gen"].append(g)
    w, g = timed("/v1/scenes/%d" % (1000 + i))
    scene["wall"].append(w); scene["gen"].append(g)
for i in range(runs):
    w, g = timed("/v1/worlds/13/tiles/2/%d/%d" % (i, i + 7))
    tile2["wall"].append(w); tile2["gen"].append(g)
print("world tiles through the server (--gen-threads %s, one request at a time, %d runs each):" % (gen_threads, runs))
print("  level-0 tile manifest: request %s; generation %s" % (fig(tile["wall"]), fig(tile["gen"])))
print("  scene manifest:        request %s; generation %s" % (fig(scene["wall"]), fig(scene["gen"])))
print("  level-0 tile / scene (generation, medians): %.2f" % (statistics.median(tile["gen"]) / statistics.median(scene["gen"])))
print("  level-2 tile manifest: request %s; generation %s" % (fig(tile2["wall"]), fig(tile2["gen"])))
print("bytes per tile and per km^2 (3 tiles per level; page = what the page fetches: no height.png):")
print("  level  side m   all blobs/tile  MB/km^2   page/tile  page gzip/tile  page gzip MB/km^2")
for level in range(9):
    tot = page = pgz = 0
    n = 3
    for k in range(n):
        tx, ty = 3 * k - 4, 2 - k
        base = "/v1/worlds/13/tiles/%d/%d/%d" % (level, tx, ty)
        m = json.loads(get(base)[0])
        for part in ["height.f32", "variant.f32", "leaf_layer.f32", "height.png"] + \
                    ["instances/%s.bin" % f["kind"] for f in m["foliage"]]:
            b, _ = get(base + "/" + part)
            tot += len(b)
            if part != "height.png":
                page += len(b)
                if len(b):
                    z, r = get(base + "/" + part, {"Accept-Encoding": "gzip"})
                    pgz += len(z)
    side = m["extent"][0]
    km2 = (side / 1000.0) ** 2
    print("  %5d  %6g   %14.0f  %8.3f   %9.0f  %14.0f  %16.3f" % (level, side, tot / n, tot / n / km2 / 1e6, page / n, pgz / n, pgz / n / km2 / 1e6))
PY
rc=$?
stop_server
exit $rc
