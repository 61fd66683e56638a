# Plant, controller and optimiser as three containers on the host's network, each a
# `whip up --nodes NODE` (its node brought to active), and a client that runs a search.
#   make docker                                          # the image, whip:latest
#   docker compose -f docker/compose.yaml up -d          # (docker-compose with compose v1)
#   docker compose -f docker/compose.yaml run --rm optimise
#   docker compose -f docker/compose.yaml down
# ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE come from the environment; runs/ (logs,
# bags) is the repository's (or WHIP_RUNS), written as its owner (the image's entrypoint
# takes the volume's owner; WHIP_UID:WHIP_GID, when set, run the containers as that user
# instead). A container that dies is restarted, and the optimiser waits for
# its node (restart_timeout), so a search goes on with the uninterrupted result.
# The system's key (docs/faults.md) is runs/.whip-key, made by the first container: a
# process on the host joins them with WHIP_KEY_FILE=runs/.whip-key.
version: "3.8"

x-whip: &whip
  image: ${WHIP_IMAGE:-whip:latest}
  network_mode: host
  ipc: host                 # Fast DDS's shared memory between the containers
  user: "${WHIP_UID:-0}:${WHIP_GID:-0}"   # root only until the entrypoint drops to runs/' owner
  environment:
    ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-0}"
    ROS_AUTOMATIC_DISCOVERY_RANGE: "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
    HOME: /home/whip
    ROS_LOG_DIR: /tmp/ros-log
    WHIP_KEY_FILE: /home/whip/runs/.whip-key   # one system's key for the three containers
  volumes:
    - ${WHIP_RUNS:-../runs}:/home/whip/runs
  restart: on-failure

services:
  plant:
    <<: *whip
    command: ["whip", "up", "--nodes", "whip_plant", "-p",
              "whip_plant:control_period:=${WHIP_CONTROL_PERIOD:-0.0001}"]
    healthcheck:
      test: ["CMD", "/opt/whip/docker/healthcheck.sh", "/whip_plant"]
      interval: 10s         # each check is a short ROS client: ~0.5 s of a core idle
      timeout: 20s          # a loaded machine starts a Python client slowly
      retries: 3
      start_period: 60s
  controller:
    <<: *whip
    command: ["whip", "up", "--nodes", "impedance_controller"]
    healthcheck:
      test: ["CMD", "/opt/whip/docker/healthcheck.sh", "/impedance_controller"]
      interval: 10s         # each check is a short ROS client: ~0.5 s of a core idle
      timeout: 20s          # a loaded machine starts a Python client slowly
      retries: 3
      start_period: 60s
  optimiser:
    <<: *whip
    command: ["whip", "up", "--nodes", "whip_optimizer", "-p",
              "whip_optimizer:restart_timeout:=30.0"]
    healthcheck:
      test: ["CMD", "/opt/whip/docker/healthcheck.sh", "/whip_optimizer"]
      interval: 10s         # each check is a short ROS client: ~0.5 s of a core idle
      timeout: 20s          # a loaded machine starts a Python client slowly
      retries: 3
      start_period: 60s
  optimise:
    <<: *whip
    restart: "no"
    profiles: [client]
    command: ["whip", "optimise", "--target", "${WHIP_TARGET:-3}",
              "--max-evaluations", "${WHIP_EVALUATIONS:-39}", "--log-name",
              "${WHIP_LOG_NAME:-compose-optimise.jsonl}", "--record", "best", "--json"]
