#!/usr/bin/env bash
# bench.sh - throughput through nginx (deploy/nginx.conf) with one, two and
# three replicas sharing a private Redis, on loopback (ctest label `bench`).
# For each replica count:
#   mix     wrk, 8 connections: 19 cached blobs (nginx HITs) for every new
#           render (a MISS rendered by a replica), median of 3 runs;
#           the proxy's cache hit ratio counted from X-Cache-Status;
#   render  wrk, 4 connections, renders only (each new): renders/s;
#   blobs   wrk, 32 connections, cached blobs only (nginx alone).
# Fewer replicas: the unused upstream entries get the `down` parameter.
# Prints a table; BENCH_OUT=FILE also writes it there. Figures depend on the
# machine and its load: they are reported, never asserted.
# Usage: bench.sh [UNDERSTORY_BIN]   env: BENCH_SECONDS (8), BENCH_RUNS (3)
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh"
BIN=${1:-${UNDERSTORY_BIN:-}}
[ -x "$BIN" ] || { echo "usage: $0 path/to/understory (or set UNDERSTORY_BIN)"; exit 2; }
need redis-server redis-cli nginx curl wrk envsubst
trap deploy_cleanup EXIT
SECS=${BENCH_SECONDS:-8}
RUNS=${BENCH_RUNS:-3}
W=128; H=96

redis_start
for n in 1 2 3; do start_replica $n; done
for n in 1 2 3; do wait_replica $n; done
A1=${RURL[1]#http://}; A2=${RURL[2]#http://}; A3=${RURL[3]#http://}
# Wait until rendering is up on every replica (it starts after listening).
for n in 1 2 3; do
    render_ready "${RURL[$n]}" || { echo "SKIP: rendering is not available on replica $n"; exit 77; }
done

# A map made here, uploaded once (shared through Redis).
"$PY" - "$T/map.png" <<'PY'
import struct, sys, zlib
w = h = 64
rows = b"".join(b"\0" + bytes(v for x in range(w) for v in ((x * 4) & 255, (y * 4) & 255, (x * y) & 255, 255)) for y in range(h))
c = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + c(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
                              + c(b"IDAT", zlib.compress(rows)) + c(b"IEND", b""))
PY
MAP=$(curl -s -H 'Content-Type: image/png' --data-binary @"$T/map.png" "${RURL[1]}/v1/maps" |
      "$PY" -c 'import json,sys; print(json.load(sys.stdin)["id"])')
# Cached blob set: every blob of two scenes.
: > "$T/blobs"
for seed in 1 2; do
    curl -s "${RURL[1]}/v1/scenes/$seed?map=$MAP" | "$PY" -c '
import json, sys
m = json.load(sys.stdin)
for g in m["grids"].values(): print(g["url"])
print(m["height_png"]["url"])
for f in m["foliage"]:
    if "url" in f: print(f["url"])' >> "$T/blobs"
done
RENDER="/v1/scenes/1/render.png?map=$MAP&width=$W&height=$H"
# Each replica has the scene generated and one render done before timing.
for n in 1 2 3; do curl -s -o /dev/null "${RURL[$n]}$RENDER&t=0"; done
log "map $MAP, $(wc -l < "$T/blobs") cached blobs, renders ${W}x${H}"

median() { sort -n | awk '{a[NR]=$1} END{print (NR%2)? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
rps() { awk '/^Requests\/sec:/{print $2}' "$1"; }

# Renders queued by a previous run (wrk closes its connections, the jobs
# still run) would slow the next one: wait until every render queue is empty.
wait_idle() {
    local n i d
    for n in 1 2 3; do
        for i in $(seq 1 300); do
            d=$(curl -s --max-time 5 "${RURL[$n]}/metrics" | awk '$1=="understory_render_queue_depth"{print int($2)}')
            [ "${d:-0}" = 0 ] && break
            sleep 0.2
        done
    done
}
SALT=0
run_wrk() {   # OUT CONNECTIONS EVERY [BLOBS]
    wait_idle
    SALT=$((SALT + 1))
    BENCH_SALT=$SALT BENCH_BLOBS=${4-$T/blobs} BENCH_RENDER=$RENDER BENCH_EVERY=$3 \
        wrk -t2 -c"$2" -d"${SECS}s" --timeout 30s -s "$here/bench_mix.lua" "$PROXY" > "$1" 2>&1 || true
}

table="$T/table"
printf '%-9s %12s %10s %10s %14s %12s %14s\n' replicas mix_req/s mix_hit% mix_p99ms mix_non2xx render/s blobs_req/s > "$table"
for k in 1 2 3; do
    case $k in
        1) start_nginx "$A1" "$A1 down" "$A1 down" ;;
        2) start_nginx "$A1" "$A2" "$A1 down" ;;
        3) start_nginx "$A1" "$A2" "$A3" ;;
    esac
    while read -r u; do curl -s -o /dev/null "$PROXY$u"; done < "$T/blobs"   # warm the cache
    : > "$T/mix.rps"; hits=0; misses=0; other=0; non2xx=0; p99s=""
    for r in $(seq 1 "$RUNS"); do
        run_wrk "$T/mix.$k.$r" 8 20
        rps "$T/mix.$k.$r" >> "$T/mix.rps"
        read -r _ _ _ _ n2 _ h _ m _ o _ _ _ p99 < <(grep '^mix:' "$T/mix.$k.$r" || echo "mix: requests 0 non2xx 0 hit 0 miss 0 other 0 p50_ms 0 p99_ms 0")
        hits=$((hits + h)); misses=$((misses + m)); other=$((other + o)); non2xx=$((non2xx + n2))
        p99s="$p99s $p99"
    done
    mix=$(median < "$T/mix.rps")
    p99=$(echo $p99s | tr ' ' '\n' | median)
    ratio=$(awk -v h=$hits -v m=$misses -v o=$other 'BEGIN{t=h+m+o; printf "%.1f", t ? 100*h/t : 0}')
    run_wrk "$T/render.$k" 4 1 ""
    run_wrk "$T/blobs.$k" 32 0
    printf '%-9s %12s %10s %10s %14s %12s %14s\n' "$k" "$mix" "$ratio" "$p99" "$non2xx" \
        "$(rps "$T/render.$k")" "$(rps "$T/blobs.$k")" >> "$table"
    log "replicas $k: mix $(cat "$T/mix.rps" | tr '\n' ' ')req/s, hits $hits misses $misses other $other"
    grep '^mix:' "$T/render.$k" "$T/blobs.$k" || true
    stop_nginx
done
hits=$(grep -c 'cache=HIT' "$T/nginx/access.log" || true)
all=$(grep -c . "$T/nginx/access.log" || true)
echo
echo "Understory through nginx on $(nproc) cores (load $(cut -d' ' -f1-3 /proc/loadavg)), ${SECS}s per run, mix median of $RUNS:"
cat "$table"
echo "access log over every run: $hits HIT of $all requests"
[ -n "${BENCH_OUT:-}" ] && cp "$table" "$BENCH_OUT"
exit 0
