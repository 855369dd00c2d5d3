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
# Checks 1-4 and 6 are tests/deploy/checks.sh, shared with the container
# tier (tests/container/stack.sh runs them through deploy/compose.yaml).
# Usage: scaleout.sh [UNDERSTORY_BIN]   (CTest passes it through the env)
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
. "$here/lib.sh"
. "$here/checks.sh"
BIN=${1:-${UNDERSTORY_BIN:-}}
[ -x "$BIN" ] || { echo "usage: $0 path/to/understory (or set UNDERSTORY_BIN)"; exit 2; }
need redis-server redis-cli nginx curl python3 envsubst sha256sum
trap deploy_cleanup EXIT

# How checks.sh reaches the parts of this stack.
replica_get() {   # N PATH OUT -> status
    curl -s -o "$3" -w '%{http_code}' --max-time 30 "${RURL[$1]}$2" || true
}
replica_post_map() { post_map "${RURL[$1]}" "$2" "$3"; }
replica_kill() { kill "-$2" "${RPID[$1]}" 2>/dev/null || true; }
replica_reap() {
    local i
    for i in $(seq 1 300); do kill -0 "${RPID[$1]}" 2>/dev/null || return 0; sleep 0.05; done
}
store_stop() { redis_stop; }
store_start() { redis_start; }
proxy_access_log() { cat "$T/nginx/access.log"; }

log "redis, three replicas, nginx"
redis_start
for n in 1 2 3; do start_replica $n; done
for n in 1 2 3; do wait_replica $n; done
start_nginx "${RURL[1]#http://}" "${RURL[2]#http://}" "${RURL[3]#http://}"
log "proxy $PROXY -> ${RURL[*]}, redis port $REDIS_PORT"

checks_proxy_cache
checks_shared_store
checks_body_limit
checks_store_outage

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
checks_failover KILL 2 1000 0
checks_failover TERM 3 2000 20
r=$(get "$PROXY/v1/scenes/3000?map=$MAP1" "$T/last")
check "one replica left: the proxy still serves ($r)" [ "${r%% *}" = 200 ]

checks_summary
if [ "$FAILS" -ne 0 ]; then
    echo "---- nginx error log"; tail -20 "$T/nginx/error.log"
    for n in 1 2 3 4; do echo "---- replica $n log"; tail -10 "$T/r$n/log" 2>/dev/null; done
    echo "$FAILS check(s) failed"
    exit 1
fi
echo "all checks passed"
