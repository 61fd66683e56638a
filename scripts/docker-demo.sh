#!/usr/bin/env bash
# make docker-demo: the demo's search (target 3, Table 1's 39 evaluations) through the
# three containers of docker/compose.yaml; its log and the best episode's bag stay in runs/.
set -euo pipefail
cd "$(dirname "$0")/.."
compose=(docker compose)
docker compose version > /dev/null 2>&1 || compose=(docker-compose)
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export WHIP_LOG_NAME=${WHIP_LOG_NAME:-docker-demo-$(date +%Y%m%d-%H%M%S).jsonl}
mkdir -p runs
trap '"${compose[@]}" -f docker/compose.yaml down' EXIT
"${compose[@]}" -f docker/compose.yaml up -d
echo "docker-demo: waiting for the three nodes to be healthy"
for _ in $(seq 120); do
    healthy=$(docker inspect --format '{{.State.Health.Status}}' \
        $("${compose[@]}" -f docker/compose.yaml ps -q) | grep -c '^healthy$' || true)
    [ "$healthy" = 3 ] && break
    sleep 1
done
"${compose[@]}" -f docker/compose.yaml run --rm optimise
echo "docker-demo: log and bag in runs/ ($WHIP_LOG_NAME)"
