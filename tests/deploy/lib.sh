# tests/deploy/lib.sh - helpers for the deploy tier (sourced by its scripts).
# Everything runs on loopback, on ports picked free at run time, in a
# private temp dir ($T) that deploy_cleanup removes; every process started
# here is recorded in $T/pids and killed by deploy_cleanup (call it from a
# trap so it runs on failure too).
set -euo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

T=$(mktemp -d "${TMPDIR:-/tmp}/understory-deploy.XXXXXX")
: > "$T/pids"
FAILS=0
# Debian's python3 (has python3-yaml; starts faster than a pyenv shim).
if [ -x /usr/bin/python3 ]; then PY=/usr/bin/python3; else PY=python3; fi

log()  { printf '[%s] %s\n' "$(date +%H:%M:%S)" "$*"; }
fail() { printf 'FAIL: %s\n' "$*"; FAILS=$((FAILS + 1)); }
ok()   { printf 'ok   %s\n' "$*"; }
# check DESCRIPTION COMMAND...: runs the command, counts a failure if it fails.
check() { local d=$1; shift; if "$@"; then ok "$d"; else fail "$d"; fi; }

# A TCP port nobody listens on right now (the kernel picks it).
free_port() {
    "$PY" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'
}

track() { echo "$1" >> "$T/pids"; }

# Kills every recorded process (by pid), then the redis-server started from
# its pid file, then removes $T unless KEEP_TMP=1.
deploy_cleanup() {
    local pid
    if [ -f "$T/pids" ]; then
        while read -r pid; do
            [ -n "$pid" ] && kill "$pid" 2>/dev/null || true
        done < "$T/pids"
    fi
    redis_stop 2>/dev/null || true
    if [ -f "$T/nginx/nginx.pid" ]; then kill "$(cat "$T/nginx/nginx.pid")" 2>/dev/null || true; fi
    sleep 0.2
    if [ -f "$T/pids" ]; then
        while read -r pid; do
            [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null || true
        done < "$T/pids"
    fi
    if [ "${KEEP_TMP:-0}" = 1 ]; then echo "kept $T"; else rm -rf "$T"; fi
}

# ---- Redis: private instance, no persistence, daemonized with a pid file.
REDIS_PORT=""
redis_start() {
    [ -n "$REDIS_PORT" ] || REDIS_PORT=$(free_port)
    mkdir -p "$T/redis"
    redis-server --port "$REDIS_PORT" --bind 127.0.0.1 --save "" --appendonly no \
        --dir "$T/redis" --daemonize yes --pidfile "$T/redis/redis.pid" \
        --logfile "$T/redis/redis.log" >/dev/null
    local i
    for i in $(seq 1 100); do
        redis-cli -p "$REDIS_PORT" ping 2>/dev/null | grep -q PONG && return 0
        sleep 0.05
    done
    echo "redis-server did not answer on port $REDIS_PORT" >&2
    cat "$T/redis/redis.log" >&2 || true
    return 1
}
redis_stop() {
    [ -f "$T/redis/redis.pid" ] || return 0
    local pid
    pid=$(cat "$T/redis/redis.pid")
    kill "$pid" 2>/dev/null || true
    local i
    for i in $(seq 1 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.05
    done
    kill -9 "$pid" 2>/dev/null || true
    rm -f "$T/redis/redis.pid"
}

# ---- Understory replicas and nginx (need $BIN, $REDIS_PORT, $src) --------------------------------------------------------------
declare -a RURL RPID
# DEPLOY_SERVE_OPTS: more options for every replica (e.g. "--render-backend none").
start_replica() {   # N [extra serve options]
    local n=$1; shift
    mkdir -p "$T/r$n"
    rm -f "$T/r$n/ready"
    "$BIN" serve --store "redis://127.0.0.1:$REDIS_PORT" --port 0 --ready-file "$T/r$n/ready" \
        --data "$T/r$n/data" --threads 4 --render-threads 1 ${DEPLOY_SERVE_OPTS:-} "$@" 2>>"$T/r$n/log" &
    RPID[$n]=$!
    track "${RPID[$n]}"
    # Not a job of this shell (no "Killed" notices), unless we wait for it.
    [ -n "${KEEP_JOB:-}" ] || disown "${RPID[$n]}"
}
wait_replica() {
    local n=$1 i
    for i in $(seq 1 300); do
        if [ -s "$T/r$n/ready" ]; then RURL[$n]=$(tr -d '\n' < "$T/r$n/ready"); return 0; fi
        kill -0 "${RPID[$n]}" 2>/dev/null || break
        sleep 0.1
    done
    if grep -q 'no Redis support' "$T/r$n/log"; then
        echo "SKIP: this build of understory has no Redis support (libhiredis-dev missing)"
        exit 77
    fi
    echo "replica $n did not start:"; cat "$T/r$n/log"
    return 1
}
# start_nginx R1 R2 R3: nginx from deploy/nginx.conf with these upstream
# entries (host:port, optionally followed by server parameters such as
# "down"); sets $PROXY. Its pid file, logs, temp files and cache are in $T/nginx.
start_nginx() {
    mkdir -p "$T/nginx"
    PROXY_PORT=$(free_port)
    export UNDERSTORY_PROXY_LISTEN="127.0.0.1:$PROXY_PORT"
    export UNDERSTORY_REPLICA_1=$1 UNDERSTORY_REPLICA_2=$2 UNDERSTORY_REPLICA_3=$3
    export NGINX_STATE_DIR="$T/nginx"
    export NGINX_ACCESS_LOG="$T/nginx/access.log"
    # THE deployment file, with only its placeholders filled in.
    envsubst '${UNDERSTORY_PROXY_LISTEN} ${UNDERSTORY_REPLICA_1} ${UNDERSTORY_REPLICA_2} ${UNDERSTORY_REPLICA_3} ${NGINX_STATE_DIR} ${NGINX_ACCESS_LOG}' \
        < "$src/deploy/nginx.conf" > "$T/nginx/nginx.conf"
    if grep -n 'UNDERSTORY_\|NGINX_STATE\|NGINX_ACCESS' "$T/nginx/nginx.conf" | grep -v '^ *[0-9]*: *#' | grep -q '\${'; then
        echo "placeholders left in the nginx configuration"; return 1
    fi
    # As root, workers would run as nobody and could not write $T: keep root.
    local g="daemon off;"
    [ "$(id -u)" = 0 ] && g="$g user root;"
    nginx -p "$T/nginx" -c "$T/nginx/nginx.conf" -e "$T/nginx/error.log" -g "$g" 2>>"$T/nginx/error.log" &
    NGINX_PID=$!
    track "$NGINX_PID"
    disown "$NGINX_PID"
    PROXY="http://127.0.0.1:$PROXY_PORT"
    local i
    for i in $(seq 1 100); do
        curl -fs -o /dev/null "$PROXY/nginx-healthz" && return 0
        sleep 0.05
    done
    echo "nginx did not start:"; cat "$T/nginx/error.log"
    return 1
}

# render_ready URL: waits while the replica is still "starting" (assets and
# render contexts come up after it listens); 0 if rendering works then.
render_ready() {
    local i j
    for i in $(seq 1 300); do
        j=$(curl -s --max-time 5 "$1/readyz" || true)
        case $j in
            *'"status":"starting"'*|"") sleep 0.1 ;;
            *'"render":{"available":true'*) return 0 ;;
            *) return 1 ;;
        esac
    done
    return 1
}

stop_nginx() {
    [ -n "${NGINX_PID:-}" ] || return 0
    kill -QUIT "$NGINX_PID" 2>/dev/null || true
    local i
    for i in $(seq 1 100); do kill -0 "$NGINX_PID" 2>/dev/null || break; sleep 0.05; done
    kill -9 "$NGINX_PID" 2>/dev/null || true
    NGINX_PID=""
}

need() {
    local c
    for c in "$@"; do
        if ! command -v "$c" >/dev/null 2>&1; then
            echo "SKIP: $c not installed (scripts/packages.txt lists it)"
            exit 77
        fi
    done
}
