#!/usr/bin/env bash
# tests/render/endpoint.sh - GET /v1/scenes/{seed}/render.png against the real
# server on a free loopback port: 200 PNG of the requested size + ETag / 304,
# the 400 paths, 503 with --render-backend none, an uploaded map renders, and
# `understory render` gives the same bytes as the endpoint (same machine).
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/../lib/server.sh"
. "$HERE/../http/common.sh"

png_size() {   # png_size FILE -> "W H" from IHDR, or nothing when not a PNG
    python3 - "$1" <<'PY'
import struct, sys
d = open(sys.argv[1], 'rb').read()
if d[:8] == b'\x89PNG\r\n\x1a\n' and d[12:16] == b'IHDR':
    print(*struct.unpack('>II', d[16:24]))
PY
}

differ() { ! cmp -s "$1" "$2"; }

sky_share() {   # sky_share FILE -> percent of pixels within 6 of the sky colour (186, 219, 222)
    python3 - "$1" <<'PY'
import struct, sys, zlib
d = open(sys.argv[1], 'rb').read()
w, h, depth, ctype = struct.unpack('>IIBB', d[16:26])
idat, p = b'', 8
while p < len(d):
    n, t = struct.unpack('>I4s', d[p:p + 8])
    if t == b'IDAT':
        idat += d[p + 8:p + 8 + n]
    p += 12 + n
raw, bpp = zlib.decompress(idat), 3 if ctype == 2 else 4
stride, prev, sky = w * bpp, bytearray(w * bpp), 0
for y in range(h):
    f, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = row[i - bpp] if i >= bpp else 0
        b, c = prev[i], prev[i - bpp] if i >= bpp else 0
        pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
        row[i] = (row[i] + [0, a, b, (a + b) // 2, a if pa <= pb and pa <= pc else (b if pb <= pc else c)][f]) & 255
    for x in range(w):
        r, g, bl = row[x * bpp:x * bpp + 3]
        sky += abs(r - 186) <= 6 and abs(g - 219) <= 6 and abs(bl - 222) <= 6
    prev = row
print(sky * 100 // (w * h))
PY
}

start_server || exit 1
wait_readyz 120 || fail "readyz never 200"
req GET /readyz
check "readyz: render available" [ "$(json 'j["render"]["available"]')" = true ]

Q="width=160&height=90"
req GET "/v1/scenes/13/render.png?$Q"
expect_code 200 "render"
expect_header Content-Type '^image/png' "render content type"
expect_header ETag '^(W/)?".+"$' "render ETag"
check "render: 160x90 PNG" [ "$(png_size "$BODY")" = "160 90" ]
cp "$BODY" "$TEST_TMP/endpoint.png"
ETAG=$(header ETag)

req GET "/v1/scenes/13/render.png?$Q" -H "If-None-Match: $ETAG"
expect_code 304 "render If-None-Match"
req GET "/v1/scenes/13/render.png?$Q"
expect_code 200 "render again"
check "render again: same bytes" cmp -s "$BODY" "$TEST_TMP/endpoint.png"

# the command line renders the same bytes through the same code path
"$UNDERSTORY_BIN" render --seed 13 --width 160 --height 90 --out "$TEST_TMP/cli.png" 2>"$TEST_TMP/cli.log"
check "understory render ran" [ -s "$TEST_TMP/cli.png" ]
check "understory render bytes == endpoint bytes" cmp -s "$TEST_TMP/cli.png" "$TEST_TMP/endpoint.png"
req GET "/v1/scenes/13/render.png?width=120&height=80&t=3.5&eye=2,1.5,2.5&target=6,7,0.5&fov=50"
expect_code 200 "render with a camera"
cp "$BODY" "$TEST_TMP/endpoint-cam.png"
"$UNDERSTORY_BIN" render --seed 13 --width 120 --height 80 --t 3.5 --eye 2,1.5,2.5 --target 6,7,0.5 --fov 50 \
    --out "$TEST_TMP/cli-cam.png" 2>>"$TEST_TMP/cli.log"
check "camera: understory render bytes == endpoint bytes" cmp -s "$TEST_TMP/cli-cam.png" "$TEST_TMP/endpoint-cam.png"
check "camera changes the picture" differ "$TEST_TMP/endpoint-cam.png" "$TEST_TMP/endpoint.png"

# ambient occlusion off: another picture, the same bytes as `understory render --ao 0`;
# ao=1 is the default (the same bytes as no ao at all)
req GET "/v1/scenes/13/render.png?$Q&ao=0"
expect_code 200 "render ao=0"
cp "$BODY" "$TEST_TMP/endpoint-noao.png"
check "ao=0 changes the picture" differ "$TEST_TMP/endpoint-noao.png" "$TEST_TMP/endpoint.png"
"$UNDERSTORY_BIN" render --seed 13 --width 160 --height 90 --ao 0 --out "$TEST_TMP/cli-noao.png" 2>>"$TEST_TMP/cli.log"
check "ao=0: understory render --ao 0 bytes == endpoint bytes" cmp -s "$TEST_TMP/cli-noao.png" "$TEST_TMP/endpoint-noao.png"
req GET "/v1/scenes/13/render.png?$Q&ao=1"
expect_code 200 "render ao=1"
check "ao=1 is the default" cmp -s "$BODY" "$TEST_TMP/endpoint.png"

# a map whose red channel is 1 everywhere puts 2 m of ground under the
# reference eye (z = 2): the default camera is raised above it and sees
# mostly ground, not the sky; an explicit eye is used as given
make_png "$TEST_TMP/high.png" 16 16 red
req POST /v1/maps --data-binary @"$TEST_TMP/high.png" -H 'Content-Type: image/png'
HIGH=$(json 'j["id"]')
req GET "/v1/scenes/13/render.png?$Q&map=$HIGH"
expect_code 200 "render a high map"
check "high map: the default camera sees mostly ground" [ "$(sky_share "$BODY")" -lt 45 ]
req GET "/v1/scenes/13/render.png?$Q&map=$HIGH&eye=1.0841471,1.0272789,2.0070560"
expect_code 200 "render a high map, eye given"
check "high map, eye given at z 2: under the ground, mostly sky" [ "$(sky_share "$BODY")" -gt 45 ]

# default size
req GET "/v1/scenes/13/render.png"
expect_code 200 "render default size"
check "render: default 1280x720" [ "$(png_size "$BODY")" = "1280 720" ]

# an uploaded map renders, and differently from the default map
make_png "$TEST_TMP/half.png" 64 64 half-red
req POST /v1/maps --data-binary @"$TEST_TMP/half.png" -H 'Content-Type: image/png'
MAP=$(json 'j["id"]')
req GET "/v1/scenes/13/render.png?$Q&map=$MAP"
expect_code 200 "render an uploaded map"
check "uploaded map: 160x90" [ "$(png_size "$BODY")" = "160 90" ]
check "uploaded map: a different picture" differ "$BODY" "$TEST_TMP/endpoint.png"

# 400 paths
for bad in "width=0" "width=4097" "height=0" "height=4097" "width=abc" "t=abc" "t=nan" "eye=1,2" \
           "eye=1,2,x" "target=1,2" "fov=0" "fov=200" "eye=1,1,1&target=1,1,1" "eye=2,2,5&target=2,2,0" \
           "eye=3.5,3.5,4" "t=1e7" "eye=1e6,0,0" "ao=2" "ao=-1" "ao=yes" "ao="; do
    req GET "/v1/scenes/13/render.png?$bad"
    expect_error 400 "render ?$bad"
done
# cameras refused by the same check as `understory render`, with a message
# naming the parameters, and the server still renders afterwards
req GET "/v1/scenes/13/render.png?eye=2,2,5&target=2,2,0"
expect_error 400 "vertical view"
check "vertical view: the message names eye, target and vertical" \
    python3 -c 'import json,sys; m=json.load(open(sys.argv[1]))["error"]["message"]; sys.exit(not ("eye" in m and "target" in m and "vertical" in m))' "$BODY"
check "vertical view: the message is not a render failure" bash -c '! grep -qi "render failed" "$1"' _ "$BODY"
"$UNDERSTORY_BIN" render --seed 13 --width 32 --height 18 --eye 2,2,5 --target 2,2,0 --out "$TEST_TMP/never.png" \
    2>"$TEST_TMP/cli-vertical.log"
check "understory render refuses the same vertical view (exit 2)" [ $? = 2 ]
check "understory render: same message" grep -q "vertical" "$TEST_TMP/cli-vertical.log"
req GET "/v1/scenes/13/render.png?eye=2,2,2&target=2,2,2"
expect_error 400 "eye == target"
check "eye == target: the message names eye and target" \
    python3 -c 'import json,sys; m=json.load(open(sys.argv[1]))["error"]["message"]; sys.exit(not ("eye" in m and "target" in m and "differ" in m))' "$BODY"
expect_healthy "after refused cameras"
req GET "/v1/scenes/13/render.png?$Q"
expect_code 200 "render after refused cameras"
check "render after refused cameras: same bytes" cmp -s "$BODY" "$TEST_TMP/endpoint.png"
req GET "/v1/scenes/13/render.png?map=0000000000000000000000000000000000000000000000000000000000000000"
check "unknown map: 404" [ "$CODE" = 404 ]
expect_healthy "after bad renders"
stop_server

# no rendering: 503 with a clear message, everything else still served
unset SERVER_DATA
start_server --render-backend none || exit 1
wait_readyz 60 || fail "readyz never 200 (backend none)"
req GET /readyz
check "readyz: render unavailable" [ "$(json 'j["render"]["available"]')" = false ]
req GET "/v1/scenes/13/render.png?$Q"
expect_error 503 "render with --render-backend none"
check "503 says why" grep -qi "render" "$BODY"
req GET "/v1/scenes/13/height.f32"
expect_code 200 "blobs still served without rendering"
req GET "/assets/shaders/terrain.vert"
expect_code 200 "assets still served"
check "served shader is the source file" cmp -s "$BODY" "$SRC/shaders/terrain.vert"
stop_server

finish
