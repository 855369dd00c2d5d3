# Helpers for the CLI tests (POSIX sh). Needs $UNDERSTORY_BIN and
# $UNDERSTORY_SOURCE_DIR (set by CTest).
set -u
: "${UNDERSTORY_BIN:?set UNDERSTORY_BIN to build/bin/understory}"
: "${UNDERSTORY_SOURCE_DIR:?set UNDERSTORY_SOURCE_DIR to the source tree}"
BIN=$UNDERSTORY_BIN
SRC=$UNDERSTORY_SOURCE_DIR
TMP=$(mktemp -d "${TMPDIR:-/tmp}/understory-cli.XXXXXX")
trap 'rm -rf "$TMP"' EXIT INT TERM
FAILS=0
PASSES=0

pass() { PASSES=$((PASSES + 1)); }
fail() { echo "FAIL: $*" >&2; FAILS=$((FAILS + 1)); }

# expect_exit CODE DESCRIPTION CMD...: run CMD, stdout -> $TMP/out, stderr -> $TMP/err
expect_exit() {
    want=$1; what=$2; shift 2
    "$@" >"$TMP/out" 2>"$TMP/err"
    got=$?
    if [ "$got" -eq "$want" ]; then pass; else
        fail "$what: exit $got, want $want (stderr: $(head -c 300 "$TMP/err"))"; fi
}

# expect_err TEXT DESCRIPTION: the last stderr contains TEXT
expect_err() {
    if grep -qF -- "$1" "$TMP/err"; then pass; else
        fail "$2: stderr lacks '$1' (stderr: $(head -c 300 "$TMP/err"))"; fi
}

finish() {
    echo "$PASSES passed, $FAILS failed"
    [ "$FAILS" -eq 0 ]
}
