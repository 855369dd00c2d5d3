# tests/deploy/lib.sh - helpers for the deploy tier (sourced by its scripts).
# Everything runs on loopback, on ports picked free at run time, in a
# private temp dir ($T) that deploy_cleanup removes; every process started
# here is recorded in $T/pids and killed by deploy_cleanup (call it from a
# trap so it runs on failure too).
set -euo pipefail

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

need() {
    local c
    for c in "$@"; do
        if ! command -v "$c" >/dev/null 2>&1; then
            echo "SKIP: $c not installed (scripts/packages.txt lists it)"
            exit 77
        fi
    done
}
