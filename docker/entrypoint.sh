#!/bin/bash
# The venv (ROS 2 from PyPI and the pinned wheels) and the built workspace, then the
# command: a node (`whip ros run PKG EXE ...`), or any `whip` command. Runs (logs, bags) go
# to /home/whip/runs, the compose file's volume.
set -e
. /opt/whip/scripts/env.sh
export WHIP_ROOT=/home/whip
exec "$@"
