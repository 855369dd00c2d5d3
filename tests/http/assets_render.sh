#!/usr/bin/env bash
# render.png?assets=<pack id> through the real server: a pack made here (a
# pure red bark PNG, a hand-written OBJ trunk of quads with usemtl) changes
# the picture where it should and nowhere else (asset_tool bark: the red
# bark turns the trunks red and leaves every other pixel byte for byte; the
# trunk model moves only the trunks); the pack is part of the picture's key
# and ETag; errors; the GPU uploads per render context are bounded (at most
# 4 packs) and a pack used once leaves the GPU and the decoded-file cache
# after --asset-idle-s; concurrent first requests for one new pack.
# Skips (77) when no render backend starts on this machine.
. "$(dirname "$0")/../lib/server.sh"
. "$(dirname "$0")/common.sh"
: "${ASSET_TOOL:?set ASSET_TOOL to build/tests/asset_tool}"
T=$TEST_TMP
metric() { curl -s "$URL/metrics" | sed -n "s/^$1 //p"; }

start_server --threads 4 --render-threads 1 --asset-idle-s 3 || exit 1
R="/v1/scenes/13/render.png?width=640&height=360&t=0"
req GET "$R"
if [ "$CODE" = 503 ] && grep -q render_unavailable "$BODY"; then
    echo "no render backend here: $(cat "$BODY")"
    stop_server
    exit 77
fi
expect_code 200 "built-in render"
cp "$BODY" "$T/builtin.png"
BUILTIN_ETAG=$(header ETag)

"$ASSET_TOOL" png 64 64 255 0 0 255 "$T/red.png"
"$ASSET_TOOL" png 64 64 0 0 255 255 "$T/blue.png"
"$ASSET_TOOL" png 16 16 0 255 0 255 "$T/green.png"
"$ASSET_TOOL" jpeg 128 128 5 "$T/moss.jpg"
# a square trunk of quads, Z up, usemtl: wider at the foot than the built-in one
cat > "$T/box.obj" <<'EOF'
# hand-written trunk: four sides and a top, quads
mtllib box.mtl
o Box
v -0.5 -0.5 -0.3
v 0.5 -0.5 -0.3
v 0.5 0.5 -0.3
v -0.5 0.5 -0.3
v -0.35 -0.35 6
v 0.35 -0.35 6
v 0.35 0.35 6
v -0.35 0.35 6
vt 0 0
vt 1 0
vt 1 7
vt 0 7
usemtl Bark
f 1/1 2/2 6/3 5/4
f 2/1 3/2 7/3 6/4
f 3/1 4/2 8/3 7/4
f 4/1 1/2 5/3 8/4
usemtl Top
f 5/1 6/2 7/3 8/4
EOF
up() { curl -s --data-binary @"$1" -H "Content-Type: $2" "$URL/v1/assets/files" | sed -n 's/^{"id":"\([0-9a-f]*\)".*/\1/p'; }
pack() {
    local out
    out=$(curl -s --data-binary "$1" "$URL/v1/assets/packs")
    printf '%s' "$out" | sed -n 's/^{"id":"\([0-9a-f]*\)".*/\1/p'
}
RED=$(up "$T/red.png" image/png); BLUE=$(up "$T/blue.png" image/png); GREEN=$(up "$T/green.png" image/png)
MOSS=$(up "$T/moss.jpg" image/jpeg); BOX=$(up "$T/box.obj" model/obj)
check "uploads answered ids" [ ${#RED} = 64 -a ${#BLUE} = 64 -a ${#GREEN} = 64 -a ${#MOSS} = 64 -a ${#BOX} = 64 ]
PR=$(pack '{"textures":{"bark":"'$RED'"}}'); PB=$(pack '{"textures":{"bark":"'$BLUE'"}}')
PR2=$(pack '{"textures":{"bark":"'$RED'"},"models":{"tree":{"file":"'$BOX'"}}}')
PB2=$(pack '{"textures":{"bark":"'$BLUE'"},"models":{"tree":{"file":"'$BOX'"}}}')
EMPTY=$(pack '{}')
check "packs answered ids" [ ${#PR} = 64 -a ${#PB} = 64 -a ${#PR2} = 64 -a ${#PB2} = 64 -a ${#EMPTY} = 64 ]

shot() {   # shot PACK FILE: render.png with the pack
    req GET "$R&assets=$1"
    expect_code 200 "render with pack ${1:0:12}"
    expect_header Content-Type '^image/png$' "render type"
    cp "$BODY" "$2"
}
shot "$PR" "$T/red-bark.png"
RED_ETAG=$(header ETag); RED_MS=$(header X-Render-Ms)
shot "$PB" "$T/blue-bark.png"
shot "$PR2" "$T/red-box.png"
shot "$PB2" "$T/blue-box.png"
echo "--- asset_tool bark (the pictures are in $T)"
check "a red bark turns the trunks red and nothing else; the trunk model moves only the trunks" \
    "$ASSET_TOOL" bark "$T/builtin.png" "$T/red-bark.png" "$T/blue-bark.png" "$T/red-box.png" "$T/blue-box.png"
if [ -n "${ASSETS_KEEP:-}" ]; then mkdir -p "$ASSETS_KEEP" && cp "$T"/*.png "$ASSETS_KEEP"/; fi

# the pack is part of the key and the validator
check "the pack changes the ETag" [ "$RED_ETAG" != "$BUILTIN_ETAG" ]
req GET "$R&assets=$PR"
check "the same pack again: the cached picture" [ "$(header X-Render-Ms)" = "$RED_MS" ]
check "same bytes" cmp -s "$BODY" "$T/red-bark.png"
req GET "$R&assets=$PR" -H "If-None-Match: $RED_ETAG"
expect_code 304 "If-None-Match with the pack's ETag"
req GET "$R" -H "If-None-Match: $RED_ETAG"
expect_code 200 "the built-in picture does not match the pack's ETag"
shot "$EMPTY" "$T/empty.png"
check "the empty pack is the built-in look" cmp -s "$T/empty.png" "$T/builtin.png"
shot "$(pack '{"textures":{"moss":"'$MOSS'"}}')" "$T/moss.png"
differ() { ! cmp -s "$1" "$2"; }
check "a JPEG moss changes the picture" differ "$T/moss.png" "$T/builtin.png"
req GET "$R&assets=$(printf 'e%.0s' $(seq 64))"; expect_error 404 "render with an unknown pack"
check "the 404 names the pack" grep -q "pack 'eeee" "$BODY"
req GET "$R&assets="; expect_error 400 "assets= empty"
req GET "$R&assets=red"; expect_error 404 "assets= not an id"
req GET "$R&assets=$PR&assets=$PB"; expect_error 400 "assets= twice"

# concurrent first requests for a new pack: one render, the same picture
PG=$(pack '{"textures":{"rock":"'$GREEN'","bark":"'$GREEN'"}}')
PIDS=
for i in 1 2 3 4; do
    curl -s -o "$T/c$i.png" -w '%{http_code}\n' "$URL$R&assets=$PG" > "$T/c$i.code" &
    PIDS="$PIDS $!"
done
wait $PIDS   # not the server, also a child of this shell
check "4 concurrent requests answered 200" [ "$(cat "$T"/c?.code | sort -u)" = 200 ]
check "the same picture for all" [ "$(md5sum "$T"/c?.png | cut -d' ' -f1 | sort -u | wc -l)" = 1 ]

# GPU uploads: at most 4 packs per render context (ur_desc.max_asset_sets)
S="/v1/scenes/13/render.png?width=96&height=54&t=0"
for slot in moss soil rock bark; do
    P=$(pack '{"textures":{"'$slot'":"'$GREEN'"}}')
    req GET "$S&assets=$P"; expect_code 200 "small render, pack with a green $slot"
done
check "at most 4 packs uploaded in the render context" [ "$(metric understory_render_asset_sets)" -le 4 ]
check "GPU bytes of those reported" [ "$(metric understory_render_asset_bytes)" -gt 0 ]
check "decoded files in the shared cache" [ "$(metric understory_asset_cache_entries)" -ge 1 ]
# nothing more: after --asset-idle-s (3 s) the packs leave the GPU and the cache
for i in $(seq 1 40); do
    [ "$(metric understory_render_asset_sets)" = 0 ] && [ "$(metric understory_asset_cache_entries)" = 0 ] && break
    sleep 0.25
done
check "idle packs dropped from the render context" [ "$(metric understory_render_asset_sets)" = 0 ]
check "and their decoded files from the cache" [ "$(metric understory_asset_cache_entries)" = 0 ]
check "counted as GPU bytes 0" [ "$(metric understory_render_asset_bytes)" = 0 ]
req GET "$R&assets=$PB" -H 'Cache-Control: no-cache'
check "a dropped pack renders again (from the picture cache or anew)" [ "$CODE" = 200 ]
req GET "/v1/scenes/14/render.png?width=640&height=360&t=0&assets=$PR"
expect_code 200 "the dropped pack, uploaded again for a new picture"
expect_healthy "after the renders"
stop_server
check "exit 0" [ "$SERVER_RC" = 0 ]
finish
