#!/usr/bin/env bash
# Build libmicrohttpd 1.0.1 from Debian's source package into .deps/mhd
# (static, no TLS), for the server's HTTP framing: Debian 12's 0.9.75 sends
# two status lines for a malformed Content-Length and passes NUL bytes of
# header values unseen (docs/api.md, "HTTP framing"). CMake uses .deps/mhd
# when it is there, else the system's libmicrohttpd-dev.
#   scripts/libmicrohttpd.sh          build unless already built
# Exit 0 when .deps/mhd is usable, 1 when it could not be built (the build
# then falls back to the system library, with the documented limits).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
ver=1.0.1
sha=a89e09fc9b4de34dde19f4fcb4faaa1ce10299b9908db1132bbfa1de47882b94
url=http://deb.debian.org/debian/pool/main/libm/libmicrohttpd/libmicrohttpd_${ver}.orig.tar.gz
prefix=$here/.deps/mhd
stamp=$prefix/.built-$ver
# The .pc file names its prefix relative to itself (pkg-config's pcfiledir),
# so .deps/mhd works wherever the tree is: a clone elsewhere, the image's
# build stage (which reuses the host's .deps/mhd from its context).
relocate() {
    sed -i 's|^prefix=.*|prefix=${pcfiledir}/../..|' "$prefix/lib/pkgconfig/libmicrohttpd.pc"
}
if [ -f "$stamp" ]; then
    relocate
    exit 0
fi
work=$here/.deps/src
mkdir -p "$work"
tarball=$work/libmicrohttpd_${ver}.orig.tar.gz
if [ ! -f "$tarball" ] || ! echo "$sha  $tarball" | sha256sum -c --quiet - 2>/dev/null; then
    echo "libmicrohttpd: fetching $url"
    curl -fsS --retry 3 -o "$tarball.part" "$url" || { echo "libmicrohttpd: download failed" >&2; exit 1; }
    mv "$tarball.part" "$tarball"
fi
echo "$sha  $tarball" | sha256sum -c --quiet - || { echo "libmicrohttpd: checksum mismatch" >&2; rm -f "$tarball"; exit 1; }
rm -rf "$work/libmicrohttpd-$ver"
tar -xzf "$tarball" -C "$work"
cd "$work/libmicrohttpd-$ver"
echo "libmicrohttpd: building $ver into $prefix"
./configure --prefix="$prefix" --enable-static --disable-shared --disable-https --without-gnutls \
    --disable-doc --disable-examples --disable-curl --disable-tools --disable-dependency-tracking \
    CFLAGS="-O2 -g" > "$work/configure.log" 2>&1 || { tail -20 "$work/configure.log" >&2; exit 1; }
make -j"$(nproc)" -C src/microhttpd > "$work/make.log" 2>&1 || { tail -20 "$work/make.log" >&2; exit 1; }
make -C src/microhttpd install > "$work/install.log" 2>&1
make install-pkgconfigDATA > /dev/null 2>&1 || true
mkdir -p "$prefix/include" "$prefix/lib/pkgconfig"
cp -f src/include/microhttpd.h "$prefix/include/"
[ -f "$prefix/lib/pkgconfig/libmicrohttpd.pc" ] || cp -f libmicrohttpd.pc "$prefix/lib/pkgconfig/"
relocate
touch "$stamp"
rm -rf "$work/libmicrohttpd-$ver"
echo "libmicrohttpd: $ver ready"
