#!/usr/bin/env bash
# assets_bench.sh - asset packs through render.png (label bench; reports,
# never asserts), 1280x720, seed 13, the server's render thread (llvmpipe
# here). Each run uploads a pack of new files (four 1024 x 1024 JPEGs for
# moss, soil, rock, bark; two 1024 x 1024 PNGs with alpha for the leaves; a
# trunk model), then times, from the client (curl time_total) and on the
# render thread (X-Render-Ms: use_assets + draw + read back + PNG encode):
#   upload      POST /v1/assets/packs: the files fetched, decoded, mip-chained
#               and checked (the decoded files stay in the shared cache)
#   first warm  the first render.png?assets= after the upload: the set from
#               the cache, the pack's GPU upload, the draw
#   repeat      the same pack again at another t (a new picture, not the
#               picture cache): the set from the cache, the upload reused
#   first cold  another new pack rendered once its files left the cache
#               (--asset-idle-s 1, waited out): fetch from the store, decode,
#               mips, GPU upload, draw: a pack nobody used for a while
#   built-in    render.png without a pack at another t, for comparison
# Median (min - max) of RUNS runs (7).
# Usage: UNDERSTORY_BIN=build/bin/understory ASSET_TOOL=build/tests/asset_tool tests/bench/assets_bench.sh
. "$(dirname "$0")/../lib/server.sh"
: "${ASSET_TOOL:?set ASSET_TOOL to build/tests/asset_tool}"
RUNS=${RUNS:-7}
SIDE=${SIDE:-1024}
start_server --threads 4 --render-threads 1 --asset-idle-s 1 || exit 1
wait_readyz 120 || exit 1
R="/v1/scenes/13/render.png?width=1280&height=720"
code=$(curl -s -o /dev/null -w '%{http_code}' "$URL$R&t=0")
[ "$code" = 200 ] || { echo "bench: no render backend here ($code)"; exit 77; }
cat > "$TEST_TMP/trunk.obj" <<'EOF'
o Trunk
v -0.3 -0.3 -0.4
v 0.3 -0.3 -0.4
v 0.3 0.3 -0.4
v -0.3 0.3 -0.4
v -0.12 -0.12 6.5
v 0.12 -0.12 6.5
v 0.12 0.12 6.5
v -0.12 0.12 6.5
vt 0 0
vt 1 0
vt 1 8
vt 0 8
usemtl Bark
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
f 3/1 4/2 8/3 7/4
f 4/1 1/2 5/3 8/4
f 5/1 6/2 7/3 8/4
EOF
id() { sed -n 's/^{"id":"\([0-9a-f]*\)".*/\1/p'; }
up() { curl -s --data-binary @"$1" -H "Content-Type: $2" "$URL/v1/assets/files" | id; }
# a pack of new files (seed $1); prints its JSON
new_pack() {
    local d="$TEST_TMP/p$1" s json='{"textures":{'
    mkdir -p "$d"
    for s in moss soil rock bark; do
        "$ASSET_TOOL" jpeg "$SIDE" "$SIDE" "$(( $1 * 10 + ${#s} ))$RANDOM" "$d/$s.jpg"
        json="$json\"$s\":\"$(up "$d/$s.jpg" image/jpeg)\","
    done
    for s in leaf_bush leaf_shrub; do
        "$ASSET_TOOL" leaf "$SIDE" "$SIDE" "$d/$s.png" "$(( $1 * 10 + ${#s} ))$RANDOM"
        json="$json\"$s\":\"$(up "$d/$s.png" image/png)\","
    done
    printf '%s' "${json%,}},\"models\":{\"tree\":{\"file\":\"$(up "$TEST_TMP/trunk.obj" model/obj)\"}}}"
}
timed() {   # timed URL -> "total_ms render_ms"
    curl -s -o /dev/null -D "$TEST_TMP/h" -w '%{time_total}' "$1" > "$TEST_TMP/t"
    local ms
    ms=$(sed -n 's/^[Xx]-[Rr]ender-[Mm]s: *\([0-9.]*\).*/\1/p' "$TEST_TMP/h")
    echo "$(python3 -c "print('%.1f' % ($(cat "$TEST_TMP/t") * 1000))") ${ms:-nan}"
}
: > "$TEST_TMP/rows"
for i in $(seq 1 "$RUNS"); do
    pack=$(new_pack "$((2 * i))")
    t0=$(date +%s%N)
    P=$(curl -s --data-binary "$pack" "$URL/v1/assets/packs" | id)
    up_ms=$(( ($(date +%s%N) - t0) / 1000000 ))
    [ ${#P} = 64 ] || { echo "bench: pack upload failed: $pack"; exit 1; }
    warm=$(timed "$URL$R&t=$i.1&assets=$P")
    rep=$(timed "$URL$R&t=$i.2&assets=$P")
    base=$(timed "$URL$R&t=$i.3")
    # a pack whose files left the cache and the GPU
    pack2=$(new_pack "$((2 * i + 1))")
    P2=$(curl -s --data-binary "$pack2" "$URL/v1/assets/packs" | id)
    for _ in $(seq 1 40); do
        e=$(curl -s "$URL/metrics" | sed -n 's/^understory_asset_cache_entries //p')
        g=$(curl -s "$URL/metrics" | sed -n 's/^understory_render_asset_sets //p')
        [ "$e" = 0 ] && [ "$g" = 0 ] && break
        sleep 0.25
    done
    cold=$(timed "$URL$R&t=$i.4&assets=$P2")
    echo "$up_ms $warm $rep $cold $base" >> "$TEST_TMP/rows"
    echo "run $i: upload $up_ms ms | first warm $warm | repeat $rep | first cold $cold | built-in $base (total ms, render ms)"
done
python3 - "$TEST_TMP/rows" "$SIDE" <<'PY'
import statistics, sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1]) if l.strip()]
names = ["pack upload (POST: fetch, decode, mips, checks)", "first render, warm cache: total", "  on the render thread",
         "repeated render (same pack): total", "  on the render thread", "first render, cold cache: total",
         "  on the render thread", "built-in render: total", "  on the render thread"]
print("\nasset packs through render.png, 1280x720, seed 13, %d runs; pack: 4 JPEG + 2 PNG %sx%s, a trunk" % (
    len(rows), sys.argv[2], sys.argv[2]))
for c, n in enumerate(names):
    v = [r[c] for r in rows]
    print("%-52s median %8.1f ms   min %8.1f   max %8.1f" % (n, statistics.median(v), min(v), max(v)))
PY
stop_server
