#!/usr/bin/env bash
# tests/viewer/viewer_test.sh CASE - one case of the viewer tier (ctest label
# `viewer`), run under Xvfb by CTest (xvfb-run -a). Needs env:
#   UNDERSTORY_BIN  build/bin/understory      VIEWER_BIN  build/bin/understory-viewer
#   IMGCMP          tests/viewer/imgcmp binary
# Cases: help, no_display, unreachable, server_error, screenshot_matches_server,
#        bad_blobs, custom, hanging, recovers, keys, assets (needs ASSET_TOOL), world
# Tolerances (docs/viewer.md): viewer vs server render.png and --local vs server
# within MAX_MAD (mean abs luma difference, 0..255) and MIN_SSIM.
set -uo pipefail

CASE=${1:?case}
MAX_MAD=${VIEWER_MAX_MAD:-1.0}
MIN_SSIM=${VIEWER_MIN_SSIM:-0.98}
W=640 H=360 TBOB=1.5 SEED=21

fail() { echo "FAIL: $*"; exit 1; }
ok() { echo "ok   $*"; }

HERE=$(cd "$(dirname "$0")" && pwd)
SERVER_PID=
if [ -f "$HERE/../lib/server.sh" ]; then
    # SERVER's helper: start_server / stop_server, private $TEST_TMP.
    # shellcheck source=/dev/null
    source "$HERE/../lib/server.sh"
    T=$TEST_TMP
else
    T=$(mktemp -d "${TMPDIR:-/tmp}/understory-viewer.XXXXXX")
    # Fallback with the same contract: temp data dir, --port 0, --ready-file.
    start_server() {
        local ready="$T/ready"
        "$UNDERSTORY_BIN" serve --port 0 --ready-file "$ready" --data "$T/data" "$@" \
            2> "$T/server.log" &
        SERVER_PID=$!
        for _ in $(seq 1 300); do
            [ -s "$ready" ] && break
            kill -0 "$SERVER_PID" 2>/dev/null || { cat "$T/server.log"; return 1; }
            sleep 0.1
        done
        [ -s "$ready" ] || { echo "server not ready after 30 s"; return 1; }
        URL=$(head -n1 "$ready")
    }
    stop_server() {
        [ -n "${SERVER_PID:-}" ] || return 0
        kill "$SERVER_PID" 2>/dev/null
        wait "$SERVER_PID" 2>/dev/null
        SERVER_PID=
    }
fi
cleanup() {
    stop_server
    if declare -F _server_cleanup >/dev/null; then _server_cleanup; else rm -rf "$T"; fi
}
trap cleanup EXIT

# Every viewer run has its own time limit, below CTest's, so a hang fails the
# case here and xvfb-run still stops its Xvfb (a CTest kill would orphan it).
VIEWER_TIMEOUT=${VIEWER_TIMEOUT:-90}
viewer() { timeout "$VIEWER_TIMEOUT" "$VIEWER_BIN" "$@"; }

case "$CASE" in
help)
    out=$(viewer --help) || fail "--help exit $?"
    for opt in --server --seed --map --recipe --local --textures --assets --screenshot --frames --width \
               --height --t --no-bob --eye --target --fov --retries --retry-delay --timeout \
               --quit-after --keys --window-readback --context --msaa; do
        grep -q -- "$opt" <<<"$out" || fail "--help does not mention $opt"
    done
    for key in Left Right W A S D Q E C B P R Esc; do
        grep -qw -- "$key" <<<"$out" || fail "--help does not mention key $key"
    done
    viewer --bogus 2>/dev/null; [ $? -eq 2 ] || fail "unknown option: exit not 2"
    viewer --seed -3 2>/dev/null; [ $? -eq 2 ] || fail "negative seed: exit not 2"
    viewer --seed 4294967296 2>/dev/null; [ $? -eq 2 ] || fail "seed over 2^32-1: exit not 2"
    ok "help lists every option and key; bad options exit 2"
    ;;
no_display)
    err=$(env -u DISPLAY -u WAYLAND_DISPLAY "$VIEWER_BIN" --local --screenshot "$T/x.png" 2>&1)
    rc=$?
    [ $rc -ne 0 ] || fail "exit 0 without a display"
    grep -qi "cannot open a window" <<<"$err" || fail "no reason given: $err"
    grep -q "DISPLAY" <<<"$err" || fail "does not name DISPLAY: $err"
    [ ! -e "$T/x.png" ] || fail "wrote a screenshot without a window"
    ok "no display: exit $rc: $err"
    ;;
unreachable)
    # A port nobody listens on: bind one, close it.
    port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()')
    start=$(date +%s)
    err=$(viewer --server "http://127.0.0.1:$port" --screenshot "$T/x.png" --width 64 --height 36 \
                 --retries 2 --retry-delay 0.2 2>&1)
    rc=$?
    echo "$err"
    [ $rc -ne 0 ] || fail "exit 0 with the server down"
    grep -q "http://127.0.0.1:$port" <<<"$err" || fail "message does not name the URL"
    grep -qiE "connect|refused" <<<"$err" || fail "message does not give the reason"
    [ "$(grep -c "retrying" <<<"$err")" -eq 2 ] || fail "expected 2 retries"
    grep -q "giving up after 3 attempts" <<<"$err" || fail "no final message"
    [ ! -e "$T/x.png" ] || fail "wrote a screenshot"
    [ $(( $(date +%s) - start )) -lt 30 ] || fail "took too long"
    ok "unreachable server: exit $rc with URL, reason and bounded retries"
    ;;
server_error)
    start_server --render-backend none || fail "start_server"
    bogus=0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef
    err=$(viewer --server "$URL" --map "$bogus" --screenshot "$T/x.png" --width 64 --height 36 \
                 --retries 0 2>&1)
    rc=$?
    echo "$err"
    [ $rc -ne 0 ] || fail "exit 0 for an unknown map"
    grep -qE "HTTP 4[0-9][0-9]" <<<"$err" || fail "no HTTP status in the message"
    grep -q "$URL/v1/scenes/13" <<<"$err" || fail "message does not name the URL"
    # The server's JSON error message is quoted after the status.
    body=$(curl -s "$URL/v1/scenes/13?map=$bogus")
    msg=$(python3 -c 'import json,sys; d=json.loads(sys.argv[1]); e=d.get("error"); print(e if isinstance(e,str) else (e or {}).get("message") or d.get("message") or "")' "$body" 2>/dev/null || true)
    if [ -n "$msg" ]; then grep -qF -- "$msg" <<<"$err" || fail "server message '$msg' not shown"; fi
    [ ! -e "$T/x.png" ] || fail "wrote a screenshot"
    ok "server error: exit $rc, message shown"
    ;;
screenshot_matches_server)
    # One server, four pictures at the same seed, size and t:
    #   v: the viewer, fetching from the server      s: the server's render.png
    #   l: the viewer with --local                   o: render.png at t + 0.1 s
    start_server || fail "start_server"
    viewer --server "$URL" --seed $SEED --screenshot "$T/v.png" --width $W --height $H --t $TBOB \
        || fail "viewer exit $?"
    "$IMGCMP" "$T/v.png" --size ${W}x${H} --min-nonsky 0.3 || fail "screenshot check"
    ok "screenshot from the server: decodes, ${W}x${H}, not empty"
    curl -sf -o "$T/s.png" "$URL/v1/scenes/$SEED/render.png?map=default&recipe=default&width=$W&height=$H&t=$TBOB" \
        || fail "server render.png"
    "$IMGCMP" "$T/s.png" --size ${W}x${H} --min-nonsky 0.3 || fail "server render check"
    "$IMGCMP" "$T/v.png" "$T/s.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "viewer and server render differ"
    ok "viewer screenshot agrees with the server's render.png"
    # What the window shows (ur_renderer_draw into the default framebuffer) is
    # the same picture.
    viewer --server "$URL" --seed $SEED --screenshot "$T/w.png" --width $W --height $H --t $TBOB \
        --window-readback || fail "viewer --window-readback exit $?"
    "$IMGCMP" "$T/w.png" "$T/s.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "the window's picture and the server render differ"
    ok "the window's framebuffer agrees with the server's render.png"
    # The comparison can fail: the bob 0.1 s later (the eye moves ~3 mm) must not pass.
    tlate=$(python3 -c "print($TBOB + 0.1)")
    curl -sf -o "$T/o.png" "$URL/v1/scenes/$SEED/render.png?width=$W&height=$H&t=$tlate" \
        || fail "server render.png at t=$tlate"
    if "$IMGCMP" "$T/v.png" "$T/o.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM"; then
        fail "a picture at t=$tlate passed the comparison"
    fi
    ok "the comparison rejects t off by 0.1 s"
    # Ambient occlusion off: --no-ao is render.png?ao=0, and another picture
    viewer --server "$URL" --seed $SEED --screenshot "$T/n.png" --width $W --height $H --t $TBOB --no-ao \
        || fail "viewer --no-ao exit $?"
    curl -sf -o "$T/sn.png" "$URL/v1/scenes/$SEED/render.png?width=$W&height=$H&t=$TBOB&ao=0" \
        || fail "server render.png?ao=0"
    "$IMGCMP" "$T/n.png" "$T/sn.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "viewer --no-ao and render.png?ao=0 differ"
    if "$IMGCMP" "$T/n.png" "$T/v.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" >/dev/null; then
        fail "--no-ao did not change the picture"
    fi
    ok "--no-ao agrees with render.png?ao=0 and differs from the default"
    viewer --local --seed $SEED --screenshot "$T/l.png" --width $W --height $H --t $TBOB \
        || fail "viewer --local exit $?"
    "$IMGCMP" "$T/l.png" "$T/v.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "--local and server pictures differ"
    if cmp -s "$T/l.png" "$T/v.png"; then echo "(--local and server: byte-identical PNGs)"; fi
    ok "--local gives the server's picture"
    # The EGL context path (the fallback when the native one fails) draws the
    # same picture in its window.
    viewer --local --context egl --window-readback --seed $SEED --screenshot "$T/e.png" --width $W \
        --height $H --t $TBOB 2> "$T/e.log" || { cat "$T/e.log"; fail "viewer --context egl exit"; }
    grep -q "context EGL" "$T/e.log" || fail "not an EGL context: $(cat "$T/e.log")"
    "$IMGCMP" "$T/e.png" "$T/v.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "the EGL window's picture differs"
    ok "an EGL context gives the same picture"
    ;;
bad_blobs)
    # A server whose blobs disagree with its manifest: a static copy of a real
    # scene with one blob cut short, one too long, and one manifest size wrong.
    # The viewer must refuse each, naming the blob, and exit non-zero.
    start_server --render-backend none || fail "start_server"
    mkdir -p "$T/www/v1/scenes" "$T/www/b/instances"
    curl -sf "$URL/v1/scenes/3" -o "$T/manifest.json" || fail "manifest"
    for b in height.f32 variant.f32 leaf_layer.f32 instances/sapling.bin instances/bush.bin \
             instances/shrub.bin instances/tree.bin; do
        curl -sf "$URL/v1/scenes/3/$b" -o "$T/www/b/$b" || fail "blob $b"
    done
    stop_server
    python3 - "$T/manifest.json" "$T/www/v1/scenes/3" <<'PY'
import json, re, sys
m = json.load(open(sys.argv[1]))
def rel(u): return "/b/" + re.sub(r"^.*/v1/scenes/3/", "", u).split("?")[0]
for g in m["grids"].values(): g["url"] = rel(g["url"])
for f in m["foliage"]: f["url"] = rel(f["url"])
json.dump(m, open(sys.argv[2], "w"))
PY
    python3 - "$T/www" "$T/port" <<'PY' 2>/dev/null &
import functools, http.server, sys
h = functools.partial(http.server.SimpleHTTPRequestHandler, directory=sys.argv[1])
s = http.server.ThreadingHTTPServer(("127.0.0.1", 0), h)
open(sys.argv[2] + ".tmp", "w").write(str(s.server_address[1]))
import os; os.rename(sys.argv[2] + ".tmp", sys.argv[2])
s.serve_forever()
PY
    SERVER_PID=$!
    for _ in $(seq 1 100); do [ -s "$T/port" ] && break; sleep 0.1; done
    [ -s "$T/port" ] || fail "static server did not start"
    static="http://127.0.0.1:$(cat "$T/port")"
    shot() { viewer --server "$static" --seed 3 --screenshot "$T/x.png" --width 64 --height 36 --retries 0 2>&1; }
    # the copy as is: loads (the assets are missing there, which is the next error)
    err=$(shot); echo "$err"
    grep -q "assets" <<<"$err" || fail "the intact copy did not get past the blobs"
    cp "$T/www/b/variant.f32" "$T/variant.f32"
    head -c -4 "$T/variant.f32" > "$T/www/b/variant.f32"
    err=$(shot); rc=$?; echo "$err"
    [ $rc -ne 0 ] || fail "a short blob: exit 0"
    grep -q "variant.f32: [0-9]* bytes, the manifest says [0-9]*" <<<"$err" || fail "short blob message"
    { cat "$T/variant.f32"; printf 'XXXX'; } > "$T/www/b/variant.f32"
    err=$(shot); rc=$?; echo "$err"
    [ $rc -ne 0 ] || fail "a long blob: exit 0"
    grep -q "variant.f32: the answer is larger than the [0-9]* byte limit" <<<"$err" || fail "long blob message"
    cp "$T/variant.f32" "$T/www/b/variant.f32"
    python3 - "$T/www/v1/scenes/3" <<'PY'
import json, sys
m = json.load(open(sys.argv[1])); m["grids"]["leaf_layer"]["bytes"] += 4
json.dump(m, open(sys.argv[1], "w"))
PY
    err=$(shot); rc=$?; echo "$err"
    [ $rc -ne 0 ] || fail "a wrong manifest size: exit 0"
    grep -q "grids.leaf_layer.bytes" <<<"$err" || fail "manifest size message"
    [ ! -e "$T/x.png" ] || fail "wrote a screenshot"
    ok "blobs that disagree with the manifest are refused, naming the blob"
    ;;
custom)
    # An uploaded map and recipe: the viewer fetching them by id from the
    # server and the viewer generating locally from the same files draw the
    # same scene (and it is not the default one).
    start_server || fail "start_server"
    python3 - "$T/map.png" <<'PY'
import struct, sys, zlib
w = h = 16
rows = b"".join(b"\0" + b"".join(bytes((16 * x, 255 - 16 * y, 8 * (x + y), 255)) for x in range(w))
                for y in range(h))
def chunk(t, d):
    return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)) \
    + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")
open(sys.argv[1], "wb").write(png)
PY
    echo '{"grid": [128, 128], "foliage": {"tree": {"limit": 12}, "bush": {"density": 8}}}' > "$T/recipe.json"
    map_id=$(curl -sf --data-binary @"$T/map.png" -H 'Content-Type: image/png' "$URL/v1/maps" |
             python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])') || fail "map upload"
    recipe_id=$(curl -sf --data-binary @"$T/recipe.json" -H 'Content-Type: application/json' \
                "$URL/v1/recipes" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])') \
        || fail "recipe upload"
    echo "map $map_id recipe $recipe_id"
    viewer --server "$URL" --seed 8 --map "$map_id" --recipe "$recipe_id" --screenshot "$T/v.png" \
        --width 320 --height 180 2> "$T/v.log" || { cat "$T/v.log"; fail "viewer exit"; }
    viewer --local --seed 8 --map "$T/map.png" --recipe "$T/recipe.json" --screenshot "$T/l.png" \
        --width 320 --height 180 2> "$T/l.log" || { cat "$T/l.log"; fail "viewer --local exit"; }
    viewer --local --seed 8 --screenshot "$T/d.png" --width 320 --height 180 2> "$T/d.log" \
        || { cat "$T/d.log"; fail "viewer --local (default) exit"; }
    cat "$T/v.log" "$T/l.log" "$T/d.log"
    grep -q "map ${map_id}, recipe ${recipe_id}" "$T/v.log" || fail "the manifest does not name the ids"
    n_v=$(grep -o '[0-9]* instances' "$T/v.log"); n_l=$(grep -o '[0-9]* instances' "$T/l.log")
    n_d=$(grep -o '[0-9]* instances' "$T/d.log")
    [ "$n_v" = "$n_l" ] || fail "instance counts differ: server $n_v, local $n_l"
    [ "$n_v" != "$n_d" ] || fail "the custom recipe did not change the counts ($n_v)"
    "$IMGCMP" "$T/l.png" "$T/v.png" --min-nonsky 0.3 --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "server and --local pictures of the custom scene differ"
    if "$IMGCMP" "$T/d.png" "$T/v.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" >/dev/null; then
        fail "the custom scene looks like the default one"
    fi
    ok "uploaded map + recipe: server and --local agree ($n_v), unlike the default scene ($n_d)"
    ;;
hanging)
    # A server that accepts connections and never answers: the window keeps
    # running while the request hangs (it is made on the loader thread), and
    # SIGTERM quits at once, cancelling the transfer (the request timeout is
    # 60 s).
    python3 - "$T/port" <<'PY' &
import os, socket, sys
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen(16)
open(sys.argv[1] + ".tmp", "w").write(str(s.getsockname()[1])); os.rename(sys.argv[1] + ".tmp", sys.argv[1])
held = []
while True:
    held.append(s.accept()[0])
PY
    SERVER_PID=$!
    for _ in $(seq 1 100); do [ -s "$T/port" ] && break; sleep 0.1; done
    [ -s "$T/port" ] || fail "the silent server did not start"
    timeout "$VIEWER_TIMEOUT" "$VIEWER_BIN" --server "http://127.0.0.1:$(cat "$T/port")" \
        --width 160 --height 90 \
        2> "$T/viewer.log" &
    vpid=$!
    sleep 3
    kill -0 $vpid 2>/dev/null || { cat "$T/viewer.log"; fail "the viewer exited while waiting"; }
    kill -TERM $vpid
    start=$(date +%s)
    wait $vpid
    rc=$?
    cat "$T/viewer.log"
    [ $rc -eq 0 ] || fail "exit $rc after SIGTERM"
    [ $(( $(date +%s) - start )) -le 5 ] || fail "took more than 5 s to quit"
    grep -q "title at exit: .*loading from" "$T/viewer.log" || fail "the title did not say it was loading"
    ok "a silent server: the window keeps running, SIGTERM quits at once"
    ;;
recovers)
    # Interactive mode with the server down: the error is reported, the viewer
    # keeps running and retries, and draws the scene once the server is up.
    port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()')
    timeout "$VIEWER_TIMEOUT" "$VIEWER_BIN" --server "http://127.0.0.1:$port" --seed 3 --width 320 --height 180 \
        --quit-after 3 2> "$T/viewer.log" &
    vpid=$!
    sleep 2
    kill -0 $vpid 2>/dev/null || { cat "$T/viewer.log"; fail "viewer exited while the server was down"; }
    "$UNDERSTORY_BIN" serve --port "$port" --ready-file "$T/ready" --data "$T/data" \
        --render-backend none 2> "$T/server.log" &
    SERVER_PID=$!
    wait $vpid
    rc=$?
    cat "$T/viewer.log"
    [ $rc -eq 0 ] || fail "viewer exit $rc (124: never loaded)"
    grep -q "retrying every" "$T/viewer.log" || fail "no retry message while the server was down"
    grep -q "http://127.0.0.1:$port" "$T/viewer.log" || fail "message does not name the URL"
    grep -q "loaded seed 3" "$T/viewer.log" || fail "no recovery message"
    ok "interactive: reported the error, retried, recovered"
    ;;
keys)
    # The interactive loop with keys (--keys presses them one per frame), in
    # --local mode: Right generates the next seed, P saves a screenshot of the
    # window, Left goes back, B/C/R run, Esc quits. The title names seed,
    # counts per kind and frame rate.
    # --window-readback: P reads the window's framebuffer (what is on screen).
    (cd "$T" && viewer --local --seed 5 --width 240 --height 135 --window-readback \
        --keys right,p,left,p,b,c,r,p,resize=320x200,p,w,look=40:-10,p,c,p,o,p,esc) 2> "$T/viewer.log" \
        || { cat "$T/viewer.log"; fail "exit $?"; }
    cat "$T/viewer.log"
    for f in understory-6-001.png understory-5-002.png understory-5-003.png; do
        "$IMGCMP" "$T/$f" --size 240x135 --min-nonsky 0.3 || fail "$f"
    done
    "$IMGCMP" "$T/understory-5-004.png" --size 320x200 --min-nonsky 0.3 || fail "after resize"
    # Bob off (B), then fly forward and look (005) and back to the reference
    # camera (C, 006): 006 is 004 again, 005 is not.
    if "$IMGCMP" "$T/understory-5-005.png" "$T/understory-5-004.png" --max-mad "$MAX_MAD" \
            --min-ssim "$MIN_SSIM" >/dev/null; then
        fail "flying did not change the view"
    fi
    "$IMGCMP" "$T/understory-5-006.png" "$T/understory-5-004.png" --max-mad "$MAX_MAD" \
        --min-ssim "$MIN_SSIM" || fail "C did not return to the reference camera (or the bob ran)"
    if "$IMGCMP" "$T/understory-6-001.png" "$T/understory-5-002.png" --max-mad "$MAX_MAD" \
            --min-ssim "$MIN_SSIM" >/dev/null; then
        fail "seed 6 and seed 5 look the same"
    fi
    # O: ambient occlusion off (007 differs from 006)
    if "$IMGCMP" "$T/understory-5-007.png" "$T/understory-5-006.png" --max-mad "$MAX_MAD" \
            --min-ssim "$MIN_SSIM" >/dev/null; then
        fail "O did not turn the ambient occlusion off"
    fi
    title=$(grep "title at exit" "$T/viewer.log")
    for w in "seed 5" "map default" "sapling" "bush" "shrub" "tree" "fps" "bob off" "ao off"; do
        grep -q "$w" <<<"$title" || fail "title lacks '$w': $title"
    done
    ok "keys: seed steps, screenshots, bob off, fly + look, C reset, ao off, reload, resize, quit; title"
    ;;
assets)
    # The test asset pack (tests/lib/make_pack.sh: JPEG moss, red bark, a
    # leaf texture with alpha, a quad trunk, a Y-up shrub): --assets draws
    # the picture of render.png?assets=ID, in a screenshot and in the window,
    # and not the built-in picture.
    : "${ASSET_TOOL:?set ASSET_TOOL}"
    start_server || fail "start_server"
    pack=$(bash "$HERE/../lib/make_pack.sh" "$URL" "$T/pack") || fail "make_pack.sh"
    echo "pack $pack"
    viewer --server "$URL" --seed $SEED --assets "$pack" --screenshot "$T/v.png" --width $W --height $H \
        --t $TBOB 2> "$T/v.log" || { cat "$T/v.log"; fail "viewer --assets exit"; }
    curl -sf -o "$T/s.png" "$URL/v1/scenes/$SEED/render.png?width=$W&height=$H&t=$TBOB&assets=$pack" \
        || fail "server render.png with the pack"
    curl -sf -o "$T/b.png" "$URL/v1/scenes/$SEED/render.png?width=$W&height=$H&t=$TBOB" \
        || fail "server render.png built-in"
    "$IMGCMP" "$T/v.png" "$T/s.png" --min-nonsky 0.3 --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "the viewer's picture with the pack differs from render.png?assets="
    ok "--assets: the viewer's screenshot agrees with render.png?assets=ID"
    viewer --server "$URL" --seed $SEED --assets "$pack" --screenshot "$T/w.png" --width $W --height $H \
        --t $TBOB --window-readback 2> "$T/w.log" || { cat "$T/w.log"; fail "viewer --window-readback exit"; }
    "$IMGCMP" "$T/w.png" "$T/s.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "the window's picture with the pack differs"
    ok "--assets: the window shows the same picture"
    if "$IMGCMP" "$T/v.png" "$T/b.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" >/dev/null; then
        fail "the pack's picture passes as the built-in one"
    fi
    ok "--assets: the built-in picture does not pass"
    viewer --server "$URL" --assets nothex --screenshot "$T/x.png" 2>/dev/null
    [ $? -eq 2 ] || fail "a malformed --assets: exit not 2"
    viewer --local --assets "$pack" --screenshot "$T/x.png" 2>/dev/null
    [ $? -eq 2 ] || fail "--assets with --local: exit not 2"
    missing=$(printf 'e%.0s' $(seq 64))
    err=$(viewer --server "$URL" --assets "$missing" --screenshot "$T/x.png" --width 64 --height 36 --retries 0 2>&1)
    rc=$?
    echo "$err"
    [ $rc -ne 0 ] || fail "an unknown pack: exit 0"
    grep -q "HTTP 404" <<<"$err" || fail "an unknown pack: no HTTP 404 in the message"
    grep -q "/v1/assets/packs/$missing" <<<"$err" || fail "an unknown pack: the URL is not named"
    [ ! -e "$T/x.png" ] || fail "wrote a screenshot without the pack"
    ok "--assets: a malformed id exits 2, an unknown pack fails naming the URL"
    ;;
world)
    # --world (docs/viewer.md, "World mode") against the real server: the
    # screenshot of a fly camera is the server's world render.png of the
    # same camera (same tiles, same renderer); walking keeps the eye 1.7 m
    # above the ground; scripted walking moves the camera and streams;
    # --local generates the tiles in-process; bad world options exit 2.
    start_server --gen-threads 2 || fail "server did not start"
    viewer --world --server "$URL" --fly --at 7.5,7.5,3 --yaw 90 --pitch -7 --view 120 --lod 8 \
        --width 320 --height 180 --screenshot "$T/world.png" 2> "$T/viewer.log" \
        || { cat "$T/viewer.log"; fail "world screenshot: exit $?"; }
    cat "$T/viewer.log"
    "$IMGCMP" "$T/world.png" --size 320x180 --min-nonsky 0.3 || fail "world screenshot"
    target=$(python3 -c "
import math
y, p = 90 * math.pi / 180, -7 * math.pi / 180
cp = math.cos(p)
print('%r,%r,%r' % (7.5 + cp * math.cos(y), 7.5 + cp * math.sin(y), 3 + math.sin(p)))")
    curl -s -o "$T/server.png" -w '%{http_code}' \
        "$URL/v1/worlds/13/render.png?width=320&height=180&eye=7.5,7.5,3&target=$target&view=120&lod=8" \
        > "$T/code" || fail "world render.png"
    [ "$(cat "$T/code")" = 200 ] || fail "world render.png: HTTP $(cat "$T/code")"
    "$IMGCMP" "$T/world.png" "$T/server.png" --max-mad "$MAX_MAD" --min-ssim "$MIN_SSIM" \
        || fail "the viewer's world differs from the server's world render.png"
    python3 - "$T/world.png" <<'PY' || fail "world screenshot: sky above, ground below"
import struct, sys, zlib
# a PNG reader for the viewer's 8-bit RGBA screenshots (filters 0-4)
d = open(sys.argv[1], 'rb').read()
w, h = struct.unpack('>II', d[16:24])
idat, i = b'', 8
while i < len(d):
    n = struct.unpack('>I', d[i:i + 4])[0]
    if d[i + 4:i + 8] == b'IDAT': idat += d[i + 8:i + 8 + n]
    i += 12 + n
raw, bpp, rows, prev = zlib.decompress(idat), 4, [], bytearray(w * 4)
for y in range(h):
    f, line = raw[y * (w * 4 + 1)], bytearray(raw[y * (w * 4 + 1) + 1:(y + 1) * (w * 4 + 1)])
    for x in range(len(line)):
        a = line[x - bpp] if x >= bpp else 0
        b, c = prev[x], prev[x - bpp] if x >= bpp else 0
        pr = a + b - c
        pa, pb, pc = abs(pr - a), abs(pr - b), abs(pr - c)
        line[x] = (line[x] + [0, a, b, (a + b) // 2, a if pa <= pb and pa <= pc else (b if pb <= pc else c)][f]) & 255
    rows.append(line)
    prev = line
sky = lambda r, x: all(abs(r[x * 4 + k] - v) <= 6 for k, v in enumerate((186, 219, 222)))
top = sum(sky(rows[y], x) for y in range(4) for x in range(w)) / (4.0 * w)
low = sum(sky(rows[y], x) for y in range(h // 2, h) for x in range(w))
print("world screenshot: sky share of the top rows %.2f, sky pixels in the lower half %d" % (top, low))
sys.exit(0 if top > 0.3 and low == 0 else 1)
PY
    # walking: ten scripted running steps of 0.25 s forward (+y), then quit
    viewer --world --server "$URL" --width 240 --height 135 --view 100 \
        --keys W,W,W,W,W,W,W,W,W,W,wait,esc 2> "$T/walk.log" || { cat "$T/walk.log"; fail "world keys: exit $?"; }
    title=$(grep "title at exit" "$T/walk.log")
    echo "$title"
    python3 - "$title" <<'PY' || fail "walking: position, mode or tiles in the title"
import re, sys
m = re.search(r"at (-?[\d.]+), (-?[\d.]+), (-?[\d.]+) - walk - tiles (\d+) loaded, (\d+) loading, (\d+) drawn", sys.argv[1])
assert m, sys.argv[1]
x, y, z, loaded, loading, drawn = float(m[1]), float(m[2]), float(m[3]), int(m[4]), int(m[5]), int(m[6])
assert abs(x - 7.5) < 0.01, x
assert abs(y - (7.5 + 10 * 1.4 * 4 * 0.25)) < 0.01, y        # 10 x 0.25 s running (4 x 1.4 m/s)
assert 1.7 < z < 4.5, z                                        # 1.7 m above the ground
assert loaded > 10 and drawn > 10, (loaded, drawn)
PY
    # --local: the tiles generated in-process
    viewer --world --local --view 60 --width 160 --height 90 --screenshot "$T/local.png" 2> "$T/local.log" \
        || { cat "$T/local.log"; fail "world --local: exit $?"; }
    "$IMGCMP" "$T/local.png" --size 160x90 --min-nonsky 0.3 || fail "world --local screenshot"
    for bad in "--at 1" "--at 1,2,3,4" "--view 5" "--lod 0" "--tiles 2" "--pitch 90" "--window-readback"; do
        # shellcheck disable=SC2086
        viewer --world $bad --screenshot "$T/never.png" 2>/dev/null; rc=$?
        [ $rc -eq 2 ] || fail "--world $bad: exit $rc, not 2"
    done
    stop_server
    ok "world: screenshot = the server's world render.png, walking 14 m on the ground, --local, bad options"
    ;;
*)
    fail "unknown case $CASE"
    ;;
esac
