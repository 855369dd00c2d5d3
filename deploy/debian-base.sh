#!/usr/bin/env bash
# deploy/debian-base.sh - a Debian 12 "bookworm" base image made from Debian's
# archive (debootstrap --variant=minbase + `import`), for machines that reach
# Debian's mirror but no image registry. Every image of deploy/ builds FROM
# its argument DEBIAN_IMAGE: pass this image's tag (docs/deploy.md).
#
# Usage: deploy/debian-base.sh [--engine podman|docker] [--tag NAME]
#                              [--max-age DAYS] [--force]
#   --engine   container engine to import into (default: podman if present)
#   --tag      image name (default localhost/understory-debian:bookworm)
#   --max-age  reuse an existing image of that name younger than DAYS days
#              (default 7; 0 always rebuilds, as does --force)
# Environment: DEBIAN_MIRROR (default http://deb.debian.org/debian),
#   DEBIAN_SECURITY_MIRROR (default http://deb.debian.org/debian-security),
#   UNDERSTORY_DEBOOTSTRAP_CACHE: directory keeping the downloaded .debs
#   between runs (default /var/cache/understory/debootstrap; optional: an
#   empty or missing directory only means downloading them again).
# Needs root (debootstrap), debootstrap and the engine. About 50 s cold.
# Prints the image's tag on its last line.
set -euo pipefail

engine=""
tag=localhost/understory-debian:bookworm
max_age=7
while [ $# -gt 0 ]; do
    case $1 in
        --engine) engine=$2; shift 2 ;;
        --tag) tag=$2; shift 2 ;;
        --max-age) max_age=$2; shift 2 ;;
        --force) max_age=0; shift ;;
        -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
        *) echo "debian-base.sh: unknown argument $1" >&2; exit 2 ;;
    esac
done
if [ -z "$engine" ]; then
    if command -v podman >/dev/null 2>&1; then engine=podman; else engine=docker; fi
fi
command -v "$engine" >/dev/null 2>&1 || { echo "debian-base.sh: $engine not found" >&2; exit 1; }
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
security=${DEBIAN_SECURITY_MIRROR:-http://deb.debian.org/debian-security}

# ---- the cache: an image of this name built less than max_age days ago.
if [ "$max_age" -gt 0 ] && "$engine" image inspect "$tag" >/dev/null 2>&1; then
    created=$("$engine" image inspect --format '{{.Created}}' "$tag" 2>/dev/null || true)
    # "2025-05-20 12:34:56.789 +0000 UTC" (podman) or RFC 3339 (docker).
    created_s=$(date -d "$(printf '%s' "$created" | sed -E 's/ [A-Z]+$//; s/T/ /; s/\.[0-9]+//')" +%s 2>/dev/null || echo 0)
    age=$(( $(date +%s) - created_s ))
    if [ "$created_s" -gt 0 ] && [ "$age" -lt $((max_age * 86400)) ]; then
        echo "debian-base.sh: reusing $tag (built $((age / 3600)) h ago; --force rebuilds)" >&2
        echo "$tag"
        exit 0
    fi
fi

command -v debootstrap >/dev/null 2>&1 || { echo "debian-base.sh: debootstrap not installed" >&2; exit 1; }
[ "$(id -u)" = 0 ] || { echo "debian-base.sh: debootstrap needs root" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/var/tmp}/understory-base.XXXXXX")
trap 'rm -rf "$work"' EXIT
root=$work/root
cache=${UNDERSTORY_DEBOOTSTRAP_CACHE:-/var/cache/understory/debootstrap}
cache_opt=()
if mkdir -p "$cache" 2>/dev/null && [ -w "$cache" ]; then
    cache_opt=(--cache-dir="$(cd "$cache" && pwd)")
fi

t0=$(date +%s)
echo "debian-base.sh: debootstrap --variant=minbase bookworm from $mirror" >&2
debootstrap --variant=minbase "${cache_opt[@]}" bookworm "$root" "$mirror" > "$work/debootstrap.log" 2>&1 || {
    tail -30 "$work/debootstrap.log" >&2
    echo "debian-base.sh: debootstrap failed (log above)" >&2
    exit 1
}

# As Debian's official images: the three suites, no documentation or man
# pages installed by later apt-get runs, downloaded lists and .debs removed.
rm -f "$root/etc/apt/sources.list"
cat > "$root/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
cat > "$root/etc/dpkg/dpkg.cfg.d/understory-slim" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-exclude /usr/share/lintian/*
EOF
cat > "$root/etc/apt/apt.conf.d/understory-clean" <<'EOF'
APT::Install-Recommends "false";
Acquire::Languages "none";
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Binary::apt::APT::Keep-Downloaded-Packages "false";
EOF
# Security and point-release updates of the base packages.
chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
    sh -c 'apt-get update -q && apt-get upgrade -y -q' > "$work/upgrade.log" 2>&1 || {
    tail -30 "$work/upgrade.log" >&2
    echo "debian-base.sh: apt-get upgrade in the new root failed (log above)" >&2
    exit 1
}
# No services started by package scripts inside an image build.
printf '#!/bin/sh\nexit 101\n' > "$root/usr/sbin/policy-rc.d"
chmod 0755 "$root/usr/sbin/policy-rc.d"
rm -rf "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/archives/*.deb "$root"/var/cache/apt/*.bin \
       "$root"/var/log/*.log "$root"/var/log/apt/* "$root"/tmp/* "$root"/root/.bash_history
find "$root/usr/share/doc" -mindepth 2 ! -name copyright ! -type d -delete 2>/dev/null || true
rm -rf "$root"/usr/share/man/* "$root"/usr/share/info/* "$root"/usr/share/locale/*
: > "$root/etc/machine-id"
rm -f "$root/etc/hostname" "$root/etc/resolv.conf"

tar --numeric-owner -C "$root" -c . | "$engine" import \
    --change 'CMD ["bash"]' \
    --change "LABEL org.opencontainers.image.title=understory-debian org.opencontainers.image.description=debootstrap-minbase-bookworm" \
    - "$tag" >/dev/null
echo "debian-base.sh: imported $tag in $(( $(date +%s) - t0 )) s" >&2
echo "$tag"
