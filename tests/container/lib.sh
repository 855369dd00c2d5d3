# tests/container/lib.sh - helpers of the container tier (sourced after
# tests/deploy/lib.sh, which gives log/check/fail, $T and $PY).
#
# The tier drives Podman (and podman-compose for the stack), as root or not,
# with no image registry: the base image is made from Debian's archive
# (deploy/debian-base.sh) and every image is built FROM it. The commands are
# those of docs/deploy.md ("Podman, offline"); the flags added on machines
# like the development one are explained there:
#   --format docker           keeps the images' HEALTHCHECK (OCI images have none)
#   --network=host            builds reach Debian's and npm's archives
#   --jobs=2                  the web and build stages of deploy/Dockerfile at once
#   --ulimit nofile=N:N --ulimit nproc=N:N
#                             Podman's default limits for root (1048576) are
#                             above the hard limits of some machines, where
#                             no container would start
# Images: UNDERSTORY_DEBIAN_IMAGE (the base; made and cached here when it is
# the default name), localhost/understory, localhost/understory-redis,
# localhost/understory-nginx, all tagged :test-tier so a developer's own
# images are left alone.

CT_BASE=${UNDERSTORY_DEBIAN_IMAGE:-localhost/understory-debian:bookworm}
CT_IMAGE=localhost/understory:test-tier
CT_REDIS=localhost/understory-redis:test-tier
CT_NGINX=localhost/understory-nginx:test-tier

# SKIP (exit 77) with the reason when no container engine runs here.
container_need_engine() {
    if ! command -v podman >/dev/null 2>&1; then
        echo "SKIP: no container engine: podman is not installed (scripts/packages.txt lists podman," \
             "runc, podman-compose, debootstrap; docs/deploy.md has the Docker commands to run by hand)"
        exit 77
    fi
    local err
    if ! err=$(podman info --format '{{.Host.OCIRuntime.Name}}' 2>&1); then
        echo "SKIP: no container engine runs here: \`podman info\` fails: $(printf '%s' "$err" | tail -1)"
        exit 77
    fi
    local c
    for c in "$@"; do
        if ! command -v "$c" >/dev/null 2>&1; then
            echo "SKIP: $c not installed (scripts/packages.txt lists it)"
            exit 77
        fi
    done
}

# Resource limits for containers and builds: as high as the hard limits of
# this shell allow, up to 16384 open files and 4096 processes.
ct_limit() {   # HARD WANT
    if [ "$1" = unlimited ] || [ "$1" -ge "$2" ]; then echo "$2"; else echo "$1"; fi
}
CT_NOFILE=$(ct_limit "$(ulimit -Hn)" 16384)
CT_NPROC=$(ct_limit "$(ulimit -Hu)" 4096)
CT_ULIMITS=(--ulimit "nofile=$CT_NOFILE:$CT_NOFILE" --ulimit "nproc=$CT_NPROC:$CT_NPROC")

# Extra CA certificates for npm inside the build (a registry reached through
# a TLS-intercepting proxy): the file the host's npm or Node trusts, if any.
ct_npm_ca_args() {
    local f=${NODE_EXTRA_CA_CERTS:-}
    if [ -z "$f" ] || [ ! -r "$f" ]; then
        f=$(npm config get cafile 2>/dev/null || true)
    fi
    if [ -n "$f" ] && [ "$f" != null ] && [ "$f" != undefined ] && [ -r "$f" ]; then
        printf '%s\n' -v "$f:/run/npm-ca.crt:ro" --build-arg NODE_EXTRA_CA_CERTS=/run/npm-ca.crt
    fi
}

# ct_build DOCKERFILE CONTEXT TAG [more podman build options]: the documented
# podman build command; prints its time; its log goes to $T/build-TAG.log.
ct_build() {
    local df=$1 ctx=$2 tag=$3 t0 t1 log
    shift 3
    log=$T/build-$(basename "$df").log
    t0=$(date +%s.%N)
    if ! podman build --format docker --network=host --jobs=2 "${CT_ULIMITS[@]}" \
            --build-arg DEBIAN_IMAGE="$CT_BASE" "$@" -f "$df" -t "$tag" "$ctx" > "$log" 2>&1; then
        tail -40 "$log"
        echo "podman build of $df failed (log above)"
        return 1
    fi
    t1=$(date +%s.%N)
    log "built $tag from $df in $("$PY" -c "print(round($t1 - $t0, 1))") s"
}

# ct_image_size TAG: size in MB as podman reports it.
ct_image_size() {
    podman image inspect --format '{{.Size}}' "$1" | awk '{ printf "%.1f", $1 / 1e6 }'
}

# ct_wait_http URL [TRIES]: waits for a 200 from URL (0.2 s apart).
ct_wait_http() {
    local i n=${2:-300}
    for i in $(seq 1 "$n"); do
        [ "$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 "$1" || true)" = 200 ] && return 0
        sleep 0.2
    done
    return 1
}

# ct_exec_get CONTAINER PATH OUT: GET http://127.0.0.1:8080PATH from inside
# the container (its own loopback); body to OUT, prints the status.
ct_exec_get() {
    local st
    st=$(podman exec "$1" curl -s -o - -w '%{stderr}%{http_code}' --max-time 30 "http://127.0.0.1:8080$2" \
         2>&1 >"$3") || true
    echo "${st:-000}" | tail -c 4
}
# ct_exec_post_map CONTAINER FILE OUT: POST FILE to /v1/maps from inside.
ct_exec_post_map() {
    local st
    st=$(podman exec -i "$1" curl -s -o - -w '%{stderr}%{http_code}' --max-time 30 \
         -H 'Content-Type: image/png' --data-binary @- "http://127.0.0.1:8080/v1/maps" \
         < "$2" 2>&1 >"$3") || true
    echo "${st:-000}" | tail -c 4
}

# ct_readyz_render FILE: 0 if the /readyz JSON in FILE says rendering is
# available through Mesa (llvmpipe) and prints the backend.
ct_readyz_render() {
    "$PY" - "$1" <<'PY'
import json, sys
try:
    j = json.load(open(sys.argv[1]))
except Exception as e:
    print("not JSON: %s" % e); sys.exit(1)
r = j.get("render", {})
print("%s, render %s" % (j.get("status"), r.get("backend", r.get("error", "?"))))
sys.exit(0 if r.get("available") is True and "llvmpipe" in str(r.get("backend", "")) else 1)
PY
}
