# syntax=docker/dockerfile:1
# deploy/Dockerfile - the Understory server image (Debian 12 "bookworm").
#
# Build from the repository root (the context must be the root, where the
# sources are; deploy/Dockerfile.dockerignore keeps build dirs, node_modules
# and .git out of the context):
#   docker build -f deploy/Dockerfile -t understory:latest .
# Run (CPU rendering through Mesa llvmpipe, data in a volume):
#   docker run --rm -p 8080:8080 -v understory-data:/var/lib/understory understory:latest
# Run against a shared Redis (several replicas; see deploy/compose.yaml):
#   docker run ... understory:latest serve --host 0.0.0.0 --port 8080 \
#       --data /var/lib/understory --store redis://redis:6379/0 ...
#
# Three stages:
#   web    npm's production dependencies of the web page (gl-matrix), no tests
#   build  compiler + the -dev packages of scripts/packages.txt; builds only
#          the `understory` program (no viewer, no tests)
#   (last) runtime: the shared libraries the program needs, Mesa's llvmpipe
#          for EGL rendering on the CPU, a non-root user, a HEALTHCHECK.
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
FROM node:20-bookworm-slim AS web
WORKDIR /src
COPY package.json package-lock.json* ./
# --omit=dev: playwright-core, pixelmatch etc. are for the browser tests only.
RUN if [ -f package-lock.json ]; then npm ci --omit=dev --no-audit --no-fund; \
    else npm install --omit=dev --no-audit --no-fund; fi

# ---- build ------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS build
# The -dev packages of scripts/packages.txt (the project's one list), minus
# those only tests or the viewer need (sanitizer runtime, GLFW).
COPY scripts/packages.txt /tmp/packages.txt
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        build-essential cmake pkg-config \
        $(grep -E -- '-dev$' /tmp/packages.txt | grep -v -e '^libclang-rt' -e '^libglfw3-dev$') \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# Release build of the server program only; warnings are errors as in CI.
RUN cmake -S . -B /build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUNDERSTORY_WERROR=ON \
 && cmake --build /build --target understory -j"$(nproc)" \
 && install -D -m 0755 /build/bin/understory /out/usr/local/bin/understory \
 && mkdir -p /out/usr/share/understory \
 && cp -r web /out/usr/share/understory/web

# ---- runtime ----------------------------------------------------------------
FROM ${DEBIAN_IMAGE}
# Shared libraries of `understory` (libmicrohttpd, cJSON, libpng, zlib,
# OpenSSL's libcrypto, hiredis: what `ldd understory` lists), glvnd's EGL/GLES dispatchers and
# Mesa's EGL + llvmpipe (libegl-mesa0, libgl1-mesa-dri: CPU rendering),
# OSMesa for --render-backend osmesa, curl for the HEALTHCHECK.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        libmicrohttpd12 libcjson1 libpng16-16 zlib1g libssl3 libhiredis0.14 \
        libegl1 libgles2 libegl-mesa0 libgl1-mesa-dri libgbm1 libosmesa6 \
        curl ca-certificates tini \
 && rm -rf /var/lib/apt/lists/*
# An unprivileged user owning only the data directory.
RUN groupadd --system --gid 10001 understory \
 && useradd --system --uid 10001 --gid understory --home-dir /var/lib/understory \
        --shell /usr/sbin/nologin understory \
 && install -d -o understory -g understory -m 0750 /var/lib/understory
COPY --from=build /out/ /
COPY --from=web /src/node_modules /usr/share/understory/node_modules
# Mesa: render on the CPU with llvmpipe unless a GPU vendor is mounted
# (see the NVIDIA notes above); keep its shader cache in a writable place.
ENV MESA_SHADER_CACHE_DIR=/tmp/mesa-shader-cache
USER understory:understory
WORKDIR /var/lib/understory
VOLUME ["/var/lib/understory"]
EXPOSE 8080
# SIGTERM: the server stops accepting, finishes the requests in flight
# (--shutdown-timeout, 10 s by default) and exits; give it that long
# (`docker stop -t 15`, compose `stop_grace_period`). tini reaps and forwards.
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS -o /dev/null http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["/usr/bin/tini", "--", "/usr/local/bin/understory"]
# Listen on all interfaces inside the container; files for the page come
# from /usr/share/understory (the compiled-in source paths do not exist here).
CMD ["serve", "--host", "0.0.0.0", "--port", "8080", "--data", "/var/lib/understory", \
     "--web-root", "/usr/share/understory/web", \
     "--vendor-root", "/usr/share/understory/node_modules"]
