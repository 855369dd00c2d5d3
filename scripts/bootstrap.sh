#!/usr/bin/env bash
# Understory set-up on a fresh Debian 12 machine, then one of:
#   scripts/bootstrap.sh serve [serve options]   install, build, start the server (127.0.0.1:8080)
#   scripts/bootstrap.sh test                    install, build, run every test (ctest),
#                                                the container tier (images built and
#                                                run with Podman), then the ASan+UBSan
#                                                build's tests
#   scripts/bootstrap.sh bench                   install, build, run the benchmarks (prints figures)
#   scripts/bootstrap.sh build                   install and build only
# Needs root (or sudo) only to install missing Debian packages.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
mode=${1:-build}
[ $# -gt 0 ] && shift

log() { printf '\n==> %s\n' "$*"; }

install_packages() {
    local missing=()
    while read -r p; do
        [ -n "$p" ] || continue
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
    done < scripts/packages.txt
    if ! command -v node >/dev/null 2>&1; then missing+=(nodejs npm); fi
    if [ ${#missing[@]} -gt 0 ]; then
        log "installing Debian packages: ${missing[*]}"
        local sudo=""
        [ "$(id -u)" -eq 0 ] || sudo=sudo
        $sudo apt-get update -q
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
    fi
    # libmicrohttpd 1.0.1 from Debian's source package (.deps/mhd), for the
    # server's HTTP framing; without it the build uses Debian 12's 0.9.75.
    scripts/libmicrohttpd.sh || log "libmicrohttpd 1.0.1 could not be built: using the system's 0.9.75"
    if [ -f package.json ]; then
        if [ ! -d node_modules ] || [ package.json -nt node_modules ] || [ package-lock.json -nt node_modules ]; then
            log "installing npm packages"
            if [ -f package-lock.json ]; then npm ci --no-audit --no-fund; else npm install --no-audit --no-fund; fi
            touch node_modules
        fi
    fi
}

build() {
    local dir=$1; shift
    log "building in $dir"
    cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
    cmake --build "$dir" -j"$(nproc)"
}

case "$mode" in
    build)
        install_packages
        build build
        ;;
    serve)
        install_packages
        build build
        log "starting the server"
        exec build/bin/understory serve "$@"
        ;;
    test)
        install_packages
        werror=OFF
        [ "${CI:-}" = "true" ] && werror=ON
        rc=0
        build build-test -DUNDERSTORY_WERROR=$werror -DUNDERSTORY_FUZZ=ON -DCMAKE_C_COMPILER=clang
        log "running the test suite (clang, -O2)"
        (cd build-test && ctest --output-on-failure -j2 --timeout 600 -LE 'bench|container') || rc=1
        # The container tier on its own (it builds images with both cores):
        # deploy/'s images built from a Debian base made from Debian's archive,
        # run, and the compose stack under podman-compose (docs/deploy.md).
        # Skipped, with the reason, where no container engine runs.
        log "running the container tier (Podman)"
        (cd build-test && ctest --output-on-failure --timeout 2400 -L container) || rc=1
        build build-asan -DUNDERSTORY_WERROR=$werror -DUNDERSTORY_SANITIZE=ON -DCMAKE_C_COMPILER=clang \
            -DCMAKE_BUILD_TYPE=Debug
        log "running the test suite under ASan + UBSan"
        (cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
            UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
            ctest --output-on-failure -j2 --timeout 900 -LE 'browser|deploy|container|bench|once') || rc=1
        # gcc sees other warnings than clang (e.g. -Wmaybe-uninitialized at -O3):
        # build everything with it too, and run the fast tiers whose outputs must
        # not depend on the compiler (generated textures and models, LOD, PNG,
        # unit digests; golden.determinism compares the scenes themselves).
        build build-gcc -DUNDERSTORY_WERROR=$werror -DCMAKE_C_COMPILER=gcc -DCMAKE_BUILD_TYPE=Release || rc=1
        log "running the compiler-independence tests (gcc, -O3)"
        (cd build-gcc && ctest --output-on-failure -j2 --timeout 300 -R '^(unit\..*|render\.(assets|lod|camera|asset_.*|pack_draw)|gltf\.writer)$') || rc=1
        [ $rc -eq 0 ] && log "all tests passed" || log "some tests FAILED"
        exit $rc
        ;;
    bench)
        install_packages
        build build
        log "running the benchmarks"
        (cd build && ctest --output-on-failure -L bench -V)
        ;;
    *)
        echo "usage: scripts/bootstrap.sh build|serve|test|bench [options]" >&2
        exit 2
        ;;
esac
