#!/usr/bin/env bash
# The container engine for `make docker` and the suite's container test, where none runs:
#   scripts/docker-engine.sh start    # apt-installs docker.io and docker-compose if missing,
#                                     # starts dockerd; prints its pid file if it started one
#   scripts/docker-engine.sh stop     # stops the dockerd that `start` started
# dockerd runs without iptables or a bridge (containers use the host's network) and with
# the overlay2 storage driver, or vfs where overlay2 cannot mount (vfs copies each layer),
# at a low CPU priority (nice 10, inherited by builds and containers): an image built beside
# other work, as .ci/run builds it beside the test suite, takes the CPU that work leaves.
set -euo pipefail
pidfile=/run/whip-dockerd.pid
log=/tmp/whip-dockerd.log

wait_ready() {
    for _ in $(seq 60); do
        docker info > /dev/null 2>&1 && return 0
        kill -0 "$1" 2> /dev/null || return 1
        sleep 0.5
    done
    return 1
}

start_with() {            # start_with DRIVER: dockerd with that storage driver, ready or not
    nice -n 10 dockerd --iptables=false --ip6tables=false --bridge=none --storage-driver="$1" \
        --data-root "/var/lib/docker-$1" > "$log" 2>&1 &
    local pid=$!
    if wait_ready "$pid"; then
        echo "$pid" > "$pidfile"
        echo "docker-engine: dockerd ($1) started, pid $pid"
        return 0
    fi
    kill "$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
    return 1
}

case "${1:-}" in
    start)
        if docker info > /dev/null 2>&1; then
            echo "docker-engine: an engine runs already"
            exit 0
        fi
        if ! command -v dockerd > /dev/null || ! command -v docker-compose > /dev/null; then
            echo "docker-engine: installing docker.io and docker-compose (apt)"
            apt-get update -q > /dev/null
            DEBIAN_FRONTEND=noninteractive apt-get install -y -q docker.io docker-compose \
                > /dev/null
        fi
        start_with overlay2 || start_with vfs || {
            echo "docker-engine: dockerd did not start: $(tail -1 "$log")" >&2
            exit 1
        }
        ;;
    stop)
        if [ -f "$pidfile" ]; then
            kill "$(cat "$pidfile")" 2> /dev/null || true
            for _ in $(seq 40); do
                kill -0 "$(cat "$pidfile")" 2> /dev/null || break
                sleep 0.25
            done
            rm -f "$pidfile"
            echo "docker-engine: dockerd stopped"
        fi
        ;;
    *)
        echo "usage: scripts/docker-engine.sh start|stop" >&2
        exit 2
        ;;
esac
