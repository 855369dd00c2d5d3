# deploy/Dockerfile - the Understory server image (Debian 12 "bookworm").
#
# Every stage starts FROM the one base image argument DEBIAN_IMAGE, so the
# image builds from a registry's Debian (the default, debian:bookworm-slim)
# or from a local one made from Debian's archive (deploy/debian-base.sh) on
# a machine that reaches no image registry. Build from the repository root
# (deploy/Dockerfile.dockerignore keeps build dirs, node_modules and .git out
# of the context); docs/deploy.md has the exact, tested commands:
#   docker build -f deploy/Dockerfile -t understory:latest .
#   podman build --format docker --ignorefile deploy/Dockerfile.dockerignore \
#       --build-arg DEBIAN_IMAGE=localhost/understory-debian:bookworm \
#       -f deploy/Dockerfile -t localhost/understory:latest .
# Run (CPU rendering through Mesa llvmpipe; read-only root, data in a volume):
#   docker run --rm --read-only -p 8080:8080 -v understory-data:/var/lib/understory understory:latest
#
# Three stages:
#   web    Debian's nodejs + npm install the page's runtime npm packages
#          ("dependencies" of package.json: gl-matrix), nothing for tests
#   build  compiler + the -dev packages of scripts/packages.txt; configures
#          the whole tree with CMake (no source file named here) and builds
#          only the `understory` program; lists the Debian packages of the
#          libraries it links (objdump NEEDED + dpkg -S)
#   (last) runtime: those packages, Mesa's EGL + llvmpipe for rendering on
#          the CPU, tini, curl for the HEALTHCHECK, a non-root user.
#
# ---- Rendering on an NVIDIA GPU (EGL device platform) -----------------------
# The image renders on the CPU by default (Mesa llvmpipe, EGL surfaceless).
# To use an NVIDIA GPU instead, no change to the image is needed:
#   1. On the host: the NVIDIA driver and the NVIDIA Container Toolkit
#      (package nvidia-container-toolkit; `nvidia-ctk runtime configure
#      --runtime=docker` then restart dockerd).
#   2. Run with the GPU and the *graphics* capability, so the toolkit mounts
#      the driver's EGL library (libEGL_nvidia.so.0) and its glvnd vendor file
#      (/usr/share/glvnd/egl_vendor.d/10_nvidia.json) into the container:
#        docker run --gpus all \
#          -e NVIDIA_VISIBLE_DEVICES=all \
#          -e NVIDIA_DRIVER_CAPABILITIES=graphics,compute,utility \
#          understory:latest serve --host 0.0.0.0 --render-backend egl-device
#      (compose: `deploy.resources.reservations.devices` with
#      `capabilities: [gpu]`; Kubernetes: the NVIDIA device plugin and
#      `resources.limits: nvidia.com/gpu: 1`, same environment variables.)
#   3. libEGL here is glvnd's dispatcher (libegl1), which loads whichever
#      vendor is present: NVIDIA's when mounted, Mesa's otherwise. To force
#      one, set __EGL_VENDOR_LIBRARY_FILENAMES to its JSON file.
#   `--render-backend egl-device` picks an EGL device (EGL_EXT_device_
#   enumeration) without any display; the server logs "RENDER: ..." with the
#   GL_RENDERER string, which names the GPU (llvmpipe means the CPU path).
# -----------------------------------------------------------------------------

ARG DEBIAN_IMAGE=debian:bookworm-slim

# ---- web: the page's runtime npm packages (only "dependencies") -------------
FROM ${DEBIAN_IMAGE} AS web
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nodejs npm ca-certificates \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY package.json package-lock.json* ./
# NODE_EXTRA_CA_CERTS: extra CA certificates for npm where the registry is
# reached through a TLS-intercepting proxy, mounted for this build only
# (podman build -v /etc/ssl/certs/ca-certificates.crt:/run/npm-ca.crt:ro
# --build-arg NODE_EXTRA_CA_CERTS=/run/npm-ca.crt); empty: none.
ARG NODE_EXTRA_CA_CERTS=
# --omit=dev: playwright-core, pixelmatch etc. are for the tests only.
RUN if [ -z "$NODE_EXTRA_CA_CERTS" ]; then unset NODE_EXTRA_CA_CERTS; fi \
 && if [ -f package-lock.json ]; then npm ci --omit=dev --no-audit --no-fund; \
    else npm install --omit=dev --no-audit --no-fund; fi \
 && mkdir -p node_modules

# ---- build ------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS build
# The -dev packages of scripts/packages.txt (the project's one list), minus
# those only tests or the viewer need (sanitizer runtime, GLFW).
COPY scripts/packages.txt /tmp/packages.txt
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        build-essential cmake pkg-config binutils curl ca-certificates \
        $(grep -E -- '-dev$' /tmp/packages.txt | grep -v -e '^libclang-rt' -e '^libglfw3-dev$') \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# libmicrohttpd 1.0.1 from Debian's source package, linked statically (the
# server's HTTP framing, docs/api.md): reused when the context has the
# host's .deps/mhd, else downloaded from Debian's archive and built; without
# either, the system's 0.9.75 (libmicrohttpd-dev) is used.
RUN scripts/libmicrohttpd.sh || echo "libmicrohttpd 1.0.1 unavailable: building with the system's"
# Release build of the server program only; warnings are errors as in CI.
# runtime-packages: the Debian package of each library the program links
# directly (libc and libgcc are in every base image).
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUNDERSTORY_WERROR=ON \
 && cmake --build /build --target understory -j"$(nproc)" \
 && install -D -m 0755 -s /build/bin/understory /out/usr/local/bin/understory \
 && mkdir -p /out/usr/share/understory \
 && cp -r web /out/usr/share/understory/web \
 && objdump -p /build/bin/understory | awk '$1 == "NEEDED" { print $2 }' > /tmp/needed \
 && : > /tmp/packages \
 && while read -r lib; do \
        path=$(ldconfig -p | awk -v l="$lib" '$1 == l && $NF ~ /^\// { print $NF; exit }'); \
        real=$(readlink -f "$path"); \
        pkg=$({ dpkg -S "$real" || dpkg -S "${real#/usr}" || dpkg -S "$path"; } 2>/dev/null | head -1 | cut -d: -f1); \
        [ -n "$pkg" ] || { echo "runtime-packages: no Debian package for $lib ($path)" >&2; exit 1; }; \
        echo "$pkg" >> /tmp/packages; \
    done < /tmp/needed \
 && sort -u /tmp/packages | grep -v -x -e libc6 -e libgcc-s1 > /out/runtime-packages \
 && echo "runtime packages: $(tr '\n' ' ' < /out/runtime-packages)"

# ---- runtime ----------------------------------------------------------------
FROM ${DEBIAN_IMAGE}
# The libraries `understory` links (listed by the build stage), glvnd's
# EGL/GLES dispatchers and Mesa's EGL + llvmpipe (libegl-mesa0,
# libgl1-mesa-dri: CPU rendering, loaded at run time so not in that list),
# OSMesa for --render-backend osmesa, curl for the HEALTHCHECK, tini as PID 1.
COPY --from=build /out/runtime-packages /tmp/runtime-packages
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        $(cat /tmp/runtime-packages) \
        libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri libgbm1 libosmesa6 \
        curl ca-certificates tini \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log /tmp/runtime-packages
# An unprivileged user owning only the data directory.
RUN groupadd --system --gid 10001 understory \
 && useradd --system --uid 10001 --gid understory --home-dir /var/lib/understory \
        --shell /usr/sbin/nologin understory \
 && install -d -o understory -g understory -m 0750 /var/lib/understory
COPY --from=build /out/usr/ /usr/
COPY --from=web /src/node_modules /usr/share/understory/node_modules
# Mesa: render on the CPU with llvmpipe unless a GPU vendor is mounted (see
# the NVIDIA notes above). The root filesystem may be read-only (the image
# writes nothing outside its data volume), so Mesa's shader cache lives in
# the data volume too.
ENV MESA_SHADER_CACHE_DIR=/var/lib/understory/.cache
USER understory:understory
WORKDIR /var/lib/understory
VOLUME ["/var/lib/understory"]
EXPOSE 8080
# SIGTERM: the server stops accepting, finishes the requests in flight
# (--shutdown-timeout, 10 s by default) and exits 0; give it that long
# (`docker stop -t 15`, compose `stop_grace_period`). tini (PID 1) forwards
# the signal and reaps. The HEALTHCHECK needs Docker's image format
# (`podman build --format docker`; OCI images have no HEALTHCHECK field).
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS -o /dev/null http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["/usr/bin/tini", "--", "/usr/local/bin/understory"]
# Listen on all interfaces inside the container; files for the page come
# from /usr/share/understory (the compiled-in source paths do not exist here).
CMD ["serve", "--host", "0.0.0.0", "--port", "8080", "--data", "/var/lib/understory", \
     "--web-root", "/usr/share/understory/web", \
     "--vendor-root", "/usr/share/understory/node_modules"]
