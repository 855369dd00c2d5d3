# tests/lib/server.sh - run `understory serve` for black-box tests (bash).
#
#   . "$src/tests/lib/server.sh"
#   start_server [serve options...]  sets URL (http://127.0.0.1:PORT), SERVER_PID,
#                                    SERVER_LOG; the server gets --port 0,
#                                    --ready-file and --data "$SERVER_DATA"
#                                    (a fresh $TEST_TMP/data-N unless SERVER_DATA
#                                    is set beforehand: set it to restart on the
#                                    same data). Options given override nothing
#                                    but are appended (a later --data wins).
#   stop_server                      SIGTERM, wait (15 s, then SIGKILL); sets
#                                    SERVER_RC to the exit status.
#   kill_server                      SIGKILL, wait.
#   wait_readyz [seconds]            poll /readyz until 200 (assets and render
#                                    contexts start in the background).
#
# Needs UNDERSTORY_BIN (CTest passes build/bin/understory). TEST_TMP is a
# private temp directory removed at exit, with any server still running.
: "${UNDERSTORY_BIN:?set UNDERSTORY_BIN to build/bin/understory}"
if [ -z "${TEST_TMP:-}" ]; then
    TEST_TMP=$(mktemp -d "${TMPDIR:-/tmp}/understory-test.XXXXXX")
    _server_cleanup() {
        if [ -n "${SERVER_PID:-}" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
            kill -KILL "$SERVER_PID" 2>/dev/null
            wait "$SERVER_PID" 2>/dev/null
        fi
        rm -rf "$TEST_TMP"
    }
    trap _server_cleanup EXIT
fi
_server_n=0

start_server() {
    _server_n=$((_server_n + 1))
    local ready="$TEST_TMP/ready-$_server_n"
    SERVER_DATA=${SERVER_DATA:-$TEST_TMP/data-$_server_n}
    SERVER_LOG="$TEST_TMP/server-$_server_n.log"
    rm -f "$ready"
    "$UNDERSTORY_BIN" serve --port 0 --ready-file "$ready" --data "$SERVER_DATA" "$@" \
        2>"$SERVER_LOG" &
    SERVER_PID=$!
    local i
    for i in $(seq 1 600); do
        if [ -s "$ready" ]; then
            URL=$(tr -d '\n' < "$ready")
            return 0
        fi
        if ! kill -0 "$SERVER_PID" 2>/dev/null; then
            echo "start_server: the server exited:" >&2
            cat "$SERVER_LOG" >&2
            SERVER_PID=
            return 1
        fi
        sleep 0.05
    done
    echo "start_server: no ready file after 30 s:" >&2
    cat "$SERVER_LOG" >&2
    return 1
}

stop_server() {
    SERVER_RC=
    [ -n "${SERVER_PID:-}" ] || return 0
    kill -TERM "$SERVER_PID" 2>/dev/null
    local i
    for i in $(seq 1 300); do
        kill -0 "$SERVER_PID" 2>/dev/null || break
        sleep 0.05
    done
    if kill -0 "$SERVER_PID" 2>/dev/null; then
        echo "stop_server: still running after 15 s, killing" >&2
        kill -KILL "$SERVER_PID" 2>/dev/null
    fi
    wait "$SERVER_PID" 2>/dev/null
    SERVER_RC=$?
    SERVER_PID=
    return 0
}

kill_server() {
    [ -n "${SERVER_PID:-}" ] || return 0
    kill -KILL "$SERVER_PID" 2>/dev/null
    wait "$SERVER_PID" 2>/dev/null
    SERVER_PID=
}

wait_readyz() {
    local limit=${1:-60} i
    for i in $(seq 1 $((limit * 10))); do
        if [ "$(curl -s -o /dev/null -w '%{http_code}' "$URL/readyz")" = 200 ]; then
            return 0
        fi
        sleep 0.1
    done
    echo "wait_readyz: /readyz not 200 after $limit s" >&2
    return 1
}
