# tests/http/common.sh - assertions for the HTTP tier (bash). Sourced after
# tests/lib/server.sh.
#
#   req METHOD PATH [curl args...]   -> $CODE, body in $BODY (file), headers in $HDRS (file)
#   expect_code WANT WHAT             check $CODE
#   expect_header NAME REGEX WHAT     a response header matches (case-insensitive name)
#   expect_no_header NAME WHAT
#   expect_error STATUS WHAT          $CODE = STATUS and the body is
#                                     {"error":{"status":STATUS,"code":"...","message":"..."}}
#   expect_healthy WHAT               /healthz still answers 200
#   json EXPR                         python3 expression on the parsed body `j`
set -u
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
SRC=$(cd "$HERE/../.." && pwd)
BODY="$TEST_TMP/body"
HDRS="$TEST_TMP/headers"
PASSES=0
FAILS=0

pass() { PASSES=$((PASSES + 1)); }
fail() { echo "FAIL: $*" >&2; FAILS=$((FAILS + 1)); }
check() {   # check WHAT CMD... : passes when CMD succeeds
    local what=$1; shift
    if "$@"; then pass; else fail "$what"; fi
}

req() {
    local method=$1 path=$2; shift 2
    : > "$BODY"
    CODE=$(curl -s -X "$method" -o "$BODY" -D "$HDRS" -w '%{http_code}' "$@" "$URL$path")
}
head_req() {   # HEAD without curl's -X pitfalls
    local path=$1; shift
    CODE=$(curl -s -I -o "$HDRS" -w '%{http_code}' "$@" "$URL$path")
    : > "$BODY"
}

expect_code() {
    if [ "$CODE" = "$1" ]; then pass; else
        fail "$2: status $CODE, want $1 (body: $(head -c 300 "$BODY"))"; fi
}

header() {   # header NAME -> value of the last such header (CR stripped)
    grep -i "^$1:" "$HDRS" | tail -1 | sed -e 's/^[^:]*:[[:space:]]*//' -e 's/\r$//'
}

expect_header() {
    local v
    v=$(header "$1")
    if printf '%s' "$v" | grep -Eq -- "$2"; then pass; else
        fail "$3: header $1 is '$v', want /$2/"; fi
}

expect_no_header() {
    if grep -qi "^$1:" "$HDRS"; then fail "$2: unexpected header $(grep -i "^$1:" "$HDRS")"; else pass; fi
}

json() {
    python3 -c "
import json,sys
j=json.load(open(sys.argv[1]))
r=eval(sys.argv[2])
print(r if not isinstance(r,bool) else ('true' if r else 'false'))" "$BODY" "$1"
}

# Error bodies are checked in one python3 run at finish (spawning one per
# case dominates the tier's time on a loaded machine).
ERRN=0
expect_error() {
    local want=$1 what=$2
    expect_code "$want" "$what"
    ERRN=$((ERRN + 1))
    mkdir -p "$TEST_TMP/errors"
    cp "$BODY" "$TEST_TMP/errors/$ERRN.body"
    printf '%s\t%s\n' "$want" "$what" > "$TEST_TMP/errors/$ERRN.want"
    expect_header Content-Type '^application/json' "$what: error content type"
}

check_errors() {
    [ "$ERRN" -gt 0 ] || return 0
    local out
    out=$(python3 - "$TEST_TMP/errors" "$ERRN" <<'PY'
import json, sys
d, n = sys.argv[1], int(sys.argv[2])
for i in range(1, n + 1):
    want, what = open("%s/%d.want" % (d, i)).read().rstrip("\n").split("\t", 1)
    raw = open("%s/%d.body" % (d, i), "rb").read()
    try:
        j = json.loads(raw)
        e = j["error"]
        ok = (e["status"] == int(want) and isinstance(e["code"], str) and e["code"]
              and isinstance(e["message"], str) and len(e["message"]) > 5 and len(j) == 1)
    except Exception:
        ok = False
    print("ok" if ok else "FAIL\t%s: body is not a JSON error with status %s: %r" % (what, want, raw[:300]))
PY
)
    local line
    while IFS= read -r line; do
        if [ "$line" = ok ]; then pass; else fail "${line#FAIL?}"; fi
    done <<< "$out"
}

expect_healthy() {
    local c
    c=$(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "$URL/healthz")
    if [ "$c" = 200 ]; then pass; else fail "$1: /healthz answered $c afterwards"; fi
}

# PNG writer: make_png FILE WIDTH HEIGHT MODE (half-red | red | flat | gray16)
make_png() {
    python3 - "$@" <<'PY'
import struct, sys, zlib
path, w, h, mode = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
def chunk(t, d):
    return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
rows = []
for y in range(h):
    if mode == 'half-red':      # red = 255 on the left half (x < w/2), green 128
        rows.append(b''.join(bytes([255 if x < w // 2 else 0, 128, 0, 255]) for x in range(w)))
    elif mode == 'red':         # red = 255 everywhere (2 m of base height), green 128
        rows.append(bytes([255, 128, 40, 255]) * w)
    else:
        rows.append(bytes([40, 128, 40, 255]) * w)
raw = b''.join(b'\0' + r for r in rows)
png = (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0))
       + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))
open(path, 'wb').write(png)
PY
}

finish() {
    check_errors
    echo "$(basename "$0"): $PASSES passed, $FAILS failed"
    [ "$FAILS" -eq 0 ]
}
