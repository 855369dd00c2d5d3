#!/usr/bin/env bash
# render_http.sh - the render budget (label bench; reports, never asserts):
# a cached scene rendered at 1280x720 (4x MSAA), ambient occlusion on and
# off, measured three ways, interleaved so the machine's drift hits all alike:
#   1. in process: `understory render --seed 13 --bench N` (draw, read back,
#      encode), median and process CPU time per frame;
#   2. through the server: N sequential GET /v1/scenes/13/render.png with
#      distinct t (the scene cached, every image new): curl's time_total, and
#      the server's own X-Render-Ms (the render thread: scene check, draw,
#      read back, encode), so that total - X-Render-Ms is the HTTP path
#      (parse, queue, resume, send, receive);
#   3. the same requests with keep-alive (one curl, many URLs) to take the
#      TCP connection setup out.
# Usage: UNDERSTORY_BIN=build/bin/understory tests/bench/render_http.sh
# Env: RUNS (9), ROUNDS (2), RENDER_THREADS (1).
. "$(dirname "$0")/../lib/server.sh"
for t in curl python3; do
    command -v "$t" >/dev/null || { echo "bench: $t not installed, skipping"; exit 77; }
done
RUNS=${RUNS:-9}
ROUNDS=${ROUNDS:-2}
RENDER_THREADS=${RENDER_THREADS:-1}

median() { python3 -c 'import sys, statistics; v = [float(x) for x in sys.argv[1:]]; print("%.1f" % statistics.median(v))' "$@"; }

start_server --render-threads "$RENDER_THREADS" || exit 1
wait_readyz 120 || { echo "bench: the server never became ready"; exit 1; }
# warm up: the scene generated and cached, the render context's first frame
for ao in 1 0; do curl -s -o /dev/null "$URL/v1/scenes/13/render.png?t=1000&ao=$ao"; done

n=0
for round in $(seq 1 "$ROUNDS"); do
    for ao in 1 0; do
        echo "== round $round, ao=$ao"
        "$UNDERSTORY_BIN" render --seed 13 --bench "$RUNS" --ao "$ao" 2>/dev/null | sed -n '2,3p'
        tot=() rend=() ka=() karend=()
        for i in $(seq 1 "$RUNS"); do
            n=$((n + 1))
            out=$(curl -s -D - -o /dev/null -w 'TOTAL %{time_total}\n' "$URL/v1/scenes/13/render.png?t=$n.25&ao=$ao")
            tot+=("$(awk '/^TOTAL/ {print $2 * 1000}' <<<"$out")")
            rend+=("$(tr -d '\r' <<<"$out" | awk -F': ' 'tolower($1) == "x-render-ms" {print $2}')")
        done
        # keep-alive: one connection for all the requests
        args=()
        for i in $(seq 1 "$RUNS"); do
            n=$((n + 1))
            args+=(-o /dev/null -w 'TOTAL %{time_total}\n' "$URL/v1/scenes/13/render.png?t=$n.25&ao=$ao")
        done
        out=$(curl -s -D "$TEST_TMP/ka-headers" "${args[@]}")
        while read -r _ v; do ka+=("$(python3 -c "print($v * 1000)")"); done < <(grep '^TOTAL' <<<"$out")
        while read -r v; do karend+=("$v"); done < <(tr -d '\r' < "$TEST_TMP/ka-headers" | awk -F': ' 'tolower($1) == "x-render-ms" {print $2}')
        mt=$(median "${tot[@]}") mr=$(median "${rend[@]}") mk=$(median "${ka[@]}") mkr=$(median "${karend[@]}")
        printf 'render.png (new connection each): total median %s ms, X-Render-Ms median %s ms, HTTP path %s ms\n' \
            "$mt" "$mr" "$(python3 -c "print('%.1f' % ($mt - $mr))")"
        printf 'render.png (keep-alive):           total median %s ms, X-Render-Ms median %s ms, HTTP path %s ms\n' \
            "$mk" "$mkr" "$(python3 -c "print('%.1f' % ($mk - $mkr))")"
    done
done
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
