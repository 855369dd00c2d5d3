#!/usr/bin/env bash
# http_bench.sh - HTTP figures of `understory serve` (label bench; reports,
# never asserts):
#   1. a cached 256 KiB blob (height.f32) vs nginx serving the same bytes as
#      a static file, wrk on loopback, 64 connections, same run, alternating,
#      median of RUNS runs each: requests/s and p99 latency;
#   2. the manifest of new (uncached) scenes: curl time_total, median over
#      seeds;
#   3. the server's peak RSS (VmHWM) against --cache-mb.
# Usage: UNDERSTORY_BIN=build/bin/understory tests/bench/http_bench.sh
# Env: RUNS (3), DURATION (5s), CONNS (64), THREADS (2: server --threads,
#      nginx workers and wrk threads), CACHE_MB (64).
. "$(dirname "$0")/../lib/server.sh"
for t in wrk nginx curl python3; do
    command -v "$t" >/dev/null || { echo "bench: $t not installed, skipping"; exit 77; }
done
RUNS=${RUNS:-3}
DURATION=${DURATION:-5s}
CONNS=${CONNS:-64}
THREADS=${THREADS:-2}
CACHE_MB=${CACHE_MB:-64}

start_server --threads "$THREADS" --cache-mb "$CACHE_MB" --render-backend none \
             --max-connections 4096 || exit 1
BLOB=/v1/scenes/13/height.f32
curl -s -o "$TEST_TMP/height.f32" "$URL$BLOB"
[ "$(stat -c %s "$TEST_TMP/height.f32")" = 262144 ] || { echo "bench: blob is not 256 KiB"; exit 1; }

# nginx on another free port, serving the same bytes
NG="$TEST_TMP/nginx"
mkdir -p "$NG/root/v1/scenes/13" "$NG/tmp"
cp "$TEST_TMP/height.f32" "$NG/root/v1/scenes/13/height.f32"
chmod -R a+rX "$NG"; chmod a+x "$TEST_TMP"   # nginx workers may run as another user
NPORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
cat > "$NG/nginx.conf" <<NGX
worker_processes $THREADS;
daemon off;
pid $NG/nginx.pid;
error_log $NG/error.log warn;
events { worker_connections 4096; }
http {
    access_log off;
    sendfile on;
    tcp_nopush on;
    keepalive_requests 1000000;
    client_body_temp_path $NG/tmp; proxy_temp_path $NG/tmp; fastcgi_temp_path $NG/tmp;
    uwsgi_temp_path $NG/tmp; scgi_temp_path $NG/tmp;
    types { application/octet-stream f32; }
    server {
        listen 127.0.0.1:$NPORT;
        root $NG/root;
        location / { add_header Access-Control-Allow-Origin "*"; etag on; }
    }
}
NGX
nginx -c "$NG/nginx.conf" -p "$NG" 2>"$NG/stderr" &
NGINX_PID=$!
trap 'kill $NGINX_PID 2>/dev/null; wait $NGINX_PID 2>/dev/null; _server_cleanup' EXIT
NURL="http://127.0.0.1:$NPORT"
for i in $(seq 1 100); do
    curl -sf -o /dev/null "$NURL$BLOB" && break
    sleep 0.05
done
cmp -s <(curl -s "$NURL$BLOB") "$TEST_TMP/height.f32" || { echo "bench: nginx does not serve the blob"; cat "$NG/stderr"; exit 1; }

# wrk: "Requests/sec" and the 99% latency line (--latency), in ms
run_wrk() {   # URL -> "rps p99ms"
    wrk -t"$THREADS" -c"$CONNS" -d"$DURATION" --latency "$1" 2>&1 | python3 -c '
import re, sys
t = sys.stdin.read()
rps = float(re.search(r"Requests/sec:\s+([\d.]+)", t).group(1))
m = re.search(r"^\s+99%\s+([\d.]+)(us|ms|s)\s*$", t, re.M)
v = float(m.group(1)) * {"us": 1e-3, "ms": 1.0, "s": 1e3}[m.group(2)]
err = re.search(r"Non-2xx or 3xx responses: (\d+)", t)
print("%.0f %.2f %s" % (rps, v, err.group(1) if err else 0))'
}
median() { python3 -c 'import statistics,sys; print(statistics.median(float(x) for x in sys.argv[1:]))' "$@"; }

run_wrk "$URL$BLOB" >/dev/null   # warm-up (both)
run_wrk "$NURL$BLOB" >/dev/null
S_RPS=(); S_P99=(); N_RPS=(); N_P99=()
for r in $(seq 1 "$RUNS"); do
    read -r a b e < <(run_wrk "$URL$BLOB");  S_RPS+=("$a"); S_P99+=("$b")
    [ "$e" = 0 ] || echo "bench: understory run $r had $e non-2xx responses"
    read -r a b e < <(run_wrk "$NURL$BLOB"); N_RPS+=("$a"); N_P99+=("$b")
    echo "run $r: understory ${S_RPS[-1]} req/s p99 ${S_P99[-1]} ms | nginx ${N_RPS[-1]} req/s p99 ${N_P99[-1]} ms"
done
SR=$(median "${S_RPS[@]}"); SP=$(median "${S_P99[@]}")
NR=$(median "${N_RPS[@]}"); NP=$(median "${N_P99[@]}")

# uncached manifests
T=()
for seed in $(seq 7001 7011); do
    T+=("$(curl -s -o /dev/null -w '%{time_total}' "$URL/v1/scenes/$seed")")
done
MT=$(python3 -c 'import statistics,sys; print("%.1f" % (1e3 * statistics.median(float(x) for x in sys.argv[1:])))' "${T[@]}")
# cached manifest, for scale
CT=$(curl -s -o /dev/null -w '%{time_total}' "$URL/v1/scenes/7001")
GEN=$(curl -s "$URL/metrics" | python3 -c '
import re, sys
t = sys.stdin.read()
s = float(re.search(r"^understory_scene_generation_seconds_sum ([\d.]+)", t, re.M).group(1))
n = float(re.search(r"^understory_scene_generation_seconds_count (\d+)", t, re.M).group(1))
print("%.1f" % (1e3 * s / n))')
HWM=$(sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$SERVER_PID/status")
RSS=$(sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$SERVER_PID/status")
CB=$(curl -s "$URL/metrics" | sed -n 's/^understory_cache_bytes \([0-9]*\)$/\1/p')

echo
echo "== understory http bench ($(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); wrk -t$THREADS -c$CONNS -d$DURATION, median of $RUNS)"
printf 'cached 256 KiB blob:  understory %8.0f req/s  p99 %6.2f ms\n' "$SR" "$SP"
printf '                      nginx      %8.0f req/s  p99 %6.2f ms\n' "$NR" "$NP"
python3 -c "print('                      ratio      %.2fx nginx (target >= 0.8, p99 < 10 ms)' % ($SR / $NR))"
echo "uncached manifest:    median ${MT} ms over 11 seeds (generation alone ${GEN} ms mean; cached manifest $(python3 -c "print('%.2f' % (1e3 * $CT))") ms)"
echo "peak RSS (VmHWM):     $((HWM / 1024)) MiB (now $((RSS / 1024)) MiB; cache holds $((CB / 1048576)) MiB of --cache-mb $CACHE_MB)"
stop_server
