#!/usr/bin/env bash
# image.sh - container tier, step 2: the server image run as in production
# (tests/container/images.sh built it): read-only root filesystem and no
# tmpfs, every capability dropped, no new privileges, data in a named volume,
# published on a free loopback port. Checks:
#   1. /healthz; /readyz reports rendering available through Mesa (llvmpipe)
#      inside the container; the processes run as uid 10001; nothing but
#      the data volume is writable; the image's HEALTHCHECK passes;
#   2. a scene (manifest and every blob) byte for byte identical to the host
#      build's (UNDERSTORY_BIN, run here on loopback); a render.png that is a
#      PNG of the asked size, compared with the host's;
#   3. an uploaded map survives the container: a new container on the same
#      volume serves it;
#   4. SIGTERM (`podman stop -t 15`, the grace period of compose) with a
#      render in flight: the render completes, the container exits 0, within
#      the grace period; the time is printed (idle stop too).
# Usage: image.sh [UNDERSTORY_BIN]   (CTest passes it through the env)
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
. "$src/tests/deploy/lib.sh"
. "$src/tests/deploy/checks.sh"
. "$here/lib.sh"
BIN=${1:-${UNDERSTORY_BIN:-}}
[ -x "$BIN" ] || { echo "usage: $0 path/to/understory (or set UNDERSTORY_BIN)"; exit 2; }
container_need_engine curl
podman image exists "$CT_IMAGE" || { echo "no image $CT_IMAGE: run tests/container/images.sh first (ctest fixture)"; exit 1; }

NAME=understory-ct-$$
VOL=understory-ct-data-$$
cleanup() {
    podman rm -f -t 0 "$NAME" >/dev/null 2>&1 || true
    podman volume rm -f "$VOL" >/dev/null 2>&1 || true
    deploy_cleanup
}
trap cleanup EXIT

PORT=$(free_port)
URL=http://127.0.0.1:$PORT
run_server() {   # the production-like `podman run` (docs/deploy.md)
    podman run -d --name "$NAME" "${CT_ULIMITS[@]}" \
        --read-only --read-only-tmpfs=false --cap-drop=ALL --security-opt=no-new-privileges \
        -v "$VOL:/var/lib/understory" -p "127.0.0.1:$PORT:8080" "$CT_IMAGE" >/dev/null
}
podman volume create "$VOL" >/dev/null
run_server
log "container $NAME on $URL"
if ! ct_wait_http "$URL/healthz" 300; then
    podman logs "$NAME" 2>&1 | tail -20
    echo "the container did not answer /healthz"; exit 1
fi
ok "/healthz answers 200 from the container"

# ---- 1. readiness, rendering through Mesa, users, read-only root -----------
for i in $(seq 1 300); do
    curl -s -o "$T/readyz" --max-time 5 "$URL/readyz" || true
    grep -q '"status":"starting"' "$T/readyz" || break
    sleep 0.2
done
rc=0; r=$(ct_readyz_render "$T/readyz") || rc=$?
check "/readyz: render available through Mesa in the container ($r)" [ "$rc" = 0 ]
check "/readyz: status ready" grep -q '"status":"ready"' "$T/readyz"
podman logs "$NAME" > "$T/logs" 2>&1 || true
grep -m1 'RENDER' "$T/logs" || true
uids=$(podman exec "$NAME" sh -c 'for f in /proc/[0-9]*/status; do awk "/^Uid:/ { print \$2 }" $f; done' 2>/dev/null | sort -u | tr '\n' ' ' || true)
check "every process in the container runs as uid 10001 (uids: $uids)" [ "$uids" = "10001 " ]
check "the root filesystem is read-only (/usr/local, /tmp, /etc)" \
    podman exec "$NAME" sh -c '! touch /usr/local/x 2>/dev/null && ! touch /tmp/x 2>/dev/null && ! touch /etc/x 2>/dev/null'
check "the data volume is writable" podman exec "$NAME" sh -c 'touch /var/lib/understory/.w && rm /var/lib/understory/.w'
check "the image's HEALTHCHECK passes (podman healthcheck run)" bash -c "podman healthcheck run $NAME 2>/dev/null"

# ---- 2. the same scene as the host build's; a render -----------------------------
mkdir -p "$T/host"
"$BIN" serve --port 0 --ready-file "$T/host/ready" --data "$T/host/data" --threads 2 --render-threads 1 \
    2>>"$T/host/log" &
HPID=$!; track "$HPID"; disown "$HPID"
for i in $(seq 1 300); do [ -s "$T/host/ready" ] && break; sleep 0.1; done
HOST=$(tr -d '\n' < "$T/host/ready" 2>/dev/null || true)
[ -n "$HOST" ] || { cat "$T/host/log"; echo "the host server did not start"; exit 1; }
render_ready "$HOST" || echo "note: the host build cannot render here"
scene_same() {   # PATH: manifest and every blob it names, container vs host
    local p=$1 u n=0 bad=0
    curl -s -o "$T/cm" "$URL$p"; curl -s -o "$T/hm" "$HOST$p"
    cmp -s "$T/cm" "$T/hm" || { echo "  manifest $p differs"; return 1; }
    "$PY" - "$T/cm" > "$T/curls" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
urls = [g["url"] for g in m["grids"].values()] + [m["height_png"]["url"]]
urls += [f["url"] for f in m["foliage"] if "url" in f]
print("\n".join(urls))
PY
    while read -r u; do
        n=$((n + 1))
        curl -s -o "$T/cb" "$URL$u"; curl -s -o "$T/hb" "$HOST$u"
        if [ ! -s "$T/cb" ] || ! cmp -s "$T/cb" "$T/hb"; then bad=$((bad + 1)); echo "  blob $u differs"; fi
    done < "$T/curls"
    echo "  $p: manifest + $n blobs, $bad different, digest $(cat "$T/cb" | sha256sum | cut -c1-16)"
    [ "$n" -ge 5 ] && [ "$bad" = 0 ]
}
check "default map, seed 7: manifest and every blob identical to the host build's" scene_same "/v1/scenes/7"
make_png "$T/map.png" 40 32 5
st=$(post_map "$URL" "$T/map.png" "$T/up.json"); st2=$(post_map "$HOST" "$T/map.png" "$T/uph.json")
check "upload to the container: 201 (got $st)" [ "$st" = 201 -a "$st2" = 201 ]
MAP=$(sha "$T/map.png")
check "uploaded map, seed 1234: manifest and every blob identical to the host build's" scene_same "/v1/scenes/1234?map=$MAP"

RP="/v1/scenes/7/render.png?width=320&height=240"
rc_=$(get "$URL$RP" "$T/cr.png")
check "render.png from the container: 200 image/png ($rc_)" [ "${rc_%% *} ${rc_##* }" = "200 image/png" ]
rh_=$(get "$HOST$RP" "$T/hr.png")
rc=0; cmpr=$("$PY" - "$T/cr.png" "$T/hr.png" "${rh_%% *}" <<'PY'
import sys
from PIL import Image, ImageChops, ImageStat
c = Image.open(sys.argv[1]); c.load()
ok = c.size == (320, 240) and c.mode in ("RGB", "RGBA")
st = ImageStat.Stat(c.convert("RGB"))
ok = ok and max(st.stddev) > 5          # a scene, not a blank frame
msg = "%dx%d %s, stddev %.1f" % (c.size[0], c.size[1], c.mode, max(st.stddev))
if sys.argv[3] == "200":
    h = Image.open(sys.argv[2]).convert("RGB")
    if open(sys.argv[1], "rb").read() == open(sys.argv[2], "rb").read():
        msg += ", byte-identical to the host's render"
    else:
        d = ImageStat.Stat(ImageChops.difference(c.convert("RGB"), h)).mean
        msg += ", mean difference from the host's render %.3f" % (sum(d) / 3)
        ok = ok and sum(d) / 3 < 2.0
print(msg)
sys.exit(0 if ok else 1)
PY
) || rc=$?
check "render.png: a 320x240 picture of the scene ($cmpr)" [ "$rc" = 0 ]

# ---- 3. the data outlives the container -----------------------------------------
podman rm -f -t 15 "$NAME" >/dev/null
run_server
ct_wait_http "$URL/healthz" 300 || true
st=$(get "$URL/v1/maps/$MAP" "$T/back.png")
check "a new container on the same volume serves the uploaded map ($st)" \
    bash -c "[ '${st%% *}' = 200 ] && cmp -s '$T/back.png' '$T/map.png'"

# ---- 4. SIGTERM within the grace period ----------------------------------------
render_ready "$URL" || true
inflight() {
    local v
    v=$(curl -s --max-time 5 "$URL/metrics" | awk '$1=="understory_http_inflight_requests"{print int($2)}')
    echo $(( ${v:-1} - 1 ))
}
curl -s -o "$T/inflight.png" -w '%{http_code}' --max-time 60 \
    "$URL/v1/scenes/99/render.png?width=640&height=480" > "$T/inflight.st" &
cpid=$!
for i in $(seq 1 300); do [ "$(inflight)" -ge 1 ] && break; sleep 0.05; done
busy=$(inflight)
t0=$(date +%s.%N)
podman stop -t 15 "$NAME" >/dev/null
t1=$(date +%s.%N)
wait "$cpid" || true
code=$(podman inspect --format '{{.State.ExitCode}}' "$NAME")
busy_s=$("$PY" -c "print(round($t1 - $t0, 2))")
check "a request was in flight at SIGTERM ($busy)" [ "$busy" -ge 1 ]
check "the render in flight at SIGTERM completes (got $(cat "$T/inflight.st"))" [ "$(cat "$T/inflight.st")" = 200 ]
check "the container exits 0 on SIGTERM (exit code $code, not killed)" [ "$code" = 0 ]
check "SIGTERM with a render in flight: stopped in $busy_s s, within the 15 s grace period" \
    "$PY" -c "import sys; sys.exit(0 if $busy_s < 15 else 1)"
podman start "$NAME" >/dev/null
# Idle means started: a SIGTERM while the assets load waits for them.
ct_wait_http "$URL/healthz" 300 || true
render_ready "$URL" || true
t0=$(date +%s.%N)
podman stop -t 15 "$NAME" >/dev/null
t1=$(date +%s.%N)
idle_s=$("$PY" -c "print(round($t1 - $t0, 2))")
code=$(podman inspect --format '{{.State.ExitCode}}' "$NAME")
check "idle container: SIGTERM to exit 0 in $idle_s s (exit code $code)" \
    "$PY" -c "import sys; sys.exit(0 if $idle_s < 15 and '$code' == '0' else 1)"
log "SIGTERM measurements: $busy_s s with a render in flight, $idle_s s idle (grace period 15 s)"

if [ "$FAILS" -ne 0 ]; then
    echo "---- container log"; podman logs "$NAME" 2>&1 | tail -30
    echo "$FAILS check(s) failed"
    exit 1
fi
echo "all checks passed"
