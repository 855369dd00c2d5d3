#!/usr/bin/env bash
# images.sh - container tier, step 1 (the fixture of image.sh and stack.sh):
# the Debian base image from Debian's archive (deploy/debian-base.sh; reused
# when this machine made one less than a week ago), then the three images,
# each FROM that base with the documented `podman build` command:
#   deploy/Dockerfile        -> localhost/understory:test-tier
#   deploy/redis.Dockerfile  -> localhost/understory-redis:test-tier
#   deploy/nginx.Dockerfile  -> localhost/understory-nginx:test-tier
# and checks what each image declares: non-root user, HEALTHCHECK, stop
# signal, data volume, entrypoint; every library of the server resolved
# inside the image (ldd). Prints build times and image sizes.
# Env: UNDERSTORY_CONTAINER_FRESH=1 rebuilds the base and builds with
# --no-cache (a cold build; the tier itself uses the caches it finds).
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
. "$src/tests/deploy/lib.sh"
. "$here/lib.sh"
container_need_engine curl
trap deploy_cleanup EXIT

fresh=()
base_opts=()
if [ "${UNDERSTORY_CONTAINER_FRESH:-0}" = 1 ]; then fresh=(--no-cache); base_opts=(--force); fi

# ---- the base image ------------------------------------------------------------
t0=$(date +%s)
if [ "$CT_BASE" = localhost/understory-debian:bookworm ]; then
    if ! podman image exists "$CT_BASE" || [ ${#base_opts[@]} -gt 0 ]; then
        command -v debootstrap >/dev/null 2>&1 || {
            echo "SKIP: debootstrap not installed and no base image $CT_BASE (scripts/packages.txt lists it)"; exit 77; }
    fi
    "$src/deploy/debian-base.sh" --engine podman --tag "$CT_BASE" "${base_opts[@]}" > "$T/base.out" 2> "$T/base.log" || {
        cat "$T/base.log"; echo "deploy/debian-base.sh failed"; exit 1; }
    grep 'debian-base.sh:' "$T/base.log" || true
else
    podman image exists "$CT_BASE" || { echo "UNDERSTORY_DEBIAN_IMAGE=$CT_BASE: no such image"; exit 1; }
fi
log "base image $CT_BASE ready in $(( $(date +%s) - t0 )) s ($(ct_image_size "$CT_BASE") MB)"

# ---- the three images ------------------------------------------------------------
mapfile -t npm_ca < <(ct_npm_ca_args)
cd "$src"
ct_build deploy/Dockerfile . "$CT_IMAGE" --ignorefile deploy/Dockerfile.dockerignore "${npm_ca[@]}" "${fresh[@]}" \
    || exit 1
ct_build deploy/redis.Dockerfile deploy "$CT_REDIS" "${fresh[@]}" || exit 1
ct_build deploy/nginx.Dockerfile deploy "$CT_NGINX" "${fresh[@]}" || exit 1
grep -h 'runtime packages:' "$T/build-Dockerfile.log" | tail -1 || true

# ---- what the images declare ---------------------------------------------------
insp() { podman image inspect --format "$2" "$1" 2>/dev/null; }
user=$(insp "$CT_IMAGE" '{{.Config.User}}')
check "understory image: runs as the non-root user understory ($user)" [ "$user" = understory:understory ]
hc=$(insp "$CT_IMAGE" '{{if .Config.Healthcheck}}{{.Config.Healthcheck.Test}}{{end}}')
check "understory image: HEALTHCHECK on /healthz ($hc)" bash -c "case '$hc' in *curl*/healthz*) exit 0;; *) exit 1;; esac"
check "understory image: stop signal SIGTERM" [ "$(insp "$CT_IMAGE" '{{.Config.StopSignal}}')" = SIGTERM ]
check "understory image: data volume /var/lib/understory" \
    bash -c "podman image inspect --format '{{json .Config.Volumes}}' '$CT_IMAGE' | grep -q '\"/var/lib/understory\"'"
check "understory image: entrypoint tini -- understory" \
    [ "$(insp "$CT_IMAGE" '{{json .Config.Entrypoint}}')" = '["/usr/bin/tini","--","/usr/local/bin/understory"]' ]
podman run --rm "${CT_ULIMITS[@]}" --network=none --entrypoint /usr/bin/ldd "$CT_IMAGE" /usr/local/bin/understory \
    > "$T/ldd" 2>&1 || true
check "understory image: every library of the server resolves ($(grep -c 'not found' "$T/ldd" || true) missing)" \
    bash -c "grep -q 'libc.so' '$T/ldd' && ! grep -q 'not found' '$T/ldd'"
# libmicrohttpd 1.0.1 is linked statically when the build stage had it
# (scripts/libmicrohttpd.sh: .deps/mhd), else Debian's shared 0.9.75
if grep -q libmicrohttpd "$T/ldd"; then echo "     (libmicrohttpd: Debian's shared library)"; else echo "     (libmicrohttpd: linked statically)"; fi
podman run --rm "${CT_ULIMITS[@]}" --network=none "$CT_IMAGE" serve --help > "$T/help" 2>&1 || true
check "understory image: the program runs (serve --help)" grep -q -- '--store SPEC' "$T/help"
check "redis image: user 999, redis-server and redis-cli" bash -c \
    "[ '$(insp "$CT_REDIS" '{{.Config.User}}')' = redis:redis ] && podman run --rm ${CT_ULIMITS[*]} --network=none '$CT_REDIS' sh -c 'id -u; redis-server --version; command -v redis-cli' | grep -q -x 999"
check "nginx image: nginx, envsubst and curl, user nginx = 101" bash -c \
    "podman run --rm ${CT_ULIMITS[*]} --network=none --entrypoint sh '$CT_NGINX' -c 'nginx -v 2>&1; command -v envsubst curl; id -u nginx' > '$T/nginx-v' 2>&1 && grep -q 'nginx version' '$T/nginx-v' && grep -q -x 101 '$T/nginx-v'"
for img in "$CT_IMAGE" "$CT_REDIS" "$CT_NGINX"; do
    log "image $img: $(ct_image_size "$img") MB"
done

if [ "$FAILS" -ne 0 ]; then echo "$FAILS check(s) failed"; exit 1; fi
echo "all checks passed"
