#!/usr/bin/env bash
# Build the whip image (docker/Dockerfile) as IMAGE (default whip:latest):
#   scripts/docker-build.sh [IMAGE]
# from a copy of the repository's files in which docker/context/ holds this machine's CA
# bundle and pip configuration, for the image's pip step only (never the repository's,
# never the final image's). BASE_IMAGE (default debian:bookworm-slim) is pulled, or made
# with scripts/docker-base.sh where no registry answers.
set -euo pipefail
cd "$(dirname "$0")/.."
image=${1:-whip:latest}
# runs/, the compose file's volume, made now as the user who builds: the containers write
# into it as its owner (docker would make a missing one as root).
mkdir -p runs
# One build at a time: a second waits for the first, then takes its layers from the cache
# (.ci/run starts the suite's build early, in the background).
exec 9> "${TMPDIR:-/tmp}/whip-docker-build.lock"
flock 9
base=${BASE_IMAGE:-debian:bookworm-slim}
if ! docker image inspect "$base" > /dev/null 2>&1; then
    docker pull "$base" > /dev/null 2>&1 || bash scripts/docker-base.sh "$base"
fi
context=$(mktemp -d)
trap 'rm -rf "$context"' EXIT
git ls-files -z --cached --others --exclude-standard | tar --null -T - -cf - | tar -C "$context" -xf -
python=${PYTHON:-python3}
cert=$("$python" -m pip config get global.cert 2>/dev/null || true)
cert=${PIP_CERT:-$cert}
if [ -n "$cert" ] && [ -f "$cert" ]; then
    cp "$cert" "$context/docker/context/ca-bundle.crt"
fi
index=$("$python" -m pip config get global.index-url 2>/dev/null || true)
index=${PIP_INDEX_URL:-$index}
if [ -n "$index" ]; then
    printf '[global]\nindex-url = %s\n' "$index" > "$context/docker/context/pip.conf"
fi
docker build --network host --build-arg BASE_IMAGE="$base" -f "$context/docker/Dockerfile" \
    -t "$image" "$context"
