#!/usr/bin/env bash
# Make a Debian bookworm base image locally, for machines that reach Debian's archive but
# no image registry: debootstrap --variant=minbase from the archive apt's sources name,
# imported as IMAGE (default debian:bookworm-slim, the Dockerfile's BASE_IMAGE).
#   scripts/docker-base.sh [IMAGE]
set -euo pipefail
image=${1:-debian:bookworm-slim}
if docker image inspect "$image" > /dev/null 2>&1; then
    echo "docker-base: $image exists"
    exit 0
fi
command -v debootstrap > /dev/null || apt-get install -y -q debootstrap > /dev/null
# The archive this machine's apt uses (deb822 sources or sources.list).
mirror=$(grep -h '^URIs:' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1 | awk '{print $2}')
if [ -z "$mirror" ]; then
    mirror=$(grep -h '^deb ' /etc/apt/sources.list 2>/dev/null | head -1 | awk '{print $2}')
fi
mirror=${mirror:-http://deb.debian.org/debian}
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
echo "docker-base: debootstrap bookworm from $mirror (about two minutes)"
debootstrap --variant=minbase bookworm "$root" "$mirror" > /dev/null
rm -rf "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
tar -C "$root" -c . | docker import - "$image" > /dev/null
echo "docker-base: made $image"
