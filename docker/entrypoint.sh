#!/bin/bash
# The venv (ROS 2 from PyPI and the pinned wheels) and the built workspace, then the
# command: a node (`whip ros run PKG EXE ...`), or any `whip` command. Runs (logs, bags) go
# to /home/whip/runs, the compose file's volume. Started as root (compose's default), the
# command runs as the owner of that volume: the user who made runs/ on the host, root
# included, without anyone passing a uid.
set -e
. /opt/whip/scripts/env.sh
export WHIP_ROOT=/home/whip
if [ "$(id -u)" = 0 ] && [ -d /home/whip/runs ]; then
    owner=$(stat -c %u /home/whip/runs) group=$(stat -c %g /home/whip/runs)
    if [ "$owner" != 0 ]; then
        exec setpriv --reuid "$owner" --regid "$group" --clear-groups -- "$@"
    fi
fi
exec "$@"
