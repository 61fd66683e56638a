#!/bin/bash
# Healthy only when the node serves: a lifecycle node active, the optimiser answering its
# parameter service. Usage: healthcheck.sh /whip_plant | /impedance_controller | /whip_optimizer
set -e
. /opt/whip/scripts/env.sh
case "$1" in
    /whip_optimizer) whip ros param get /whip_optimizer output_dir --timeout 10 > /dev/null ;;
    *) [ "$(whip ros lifecycle get "$1" --timeout 10)" = "active [3]" ] ;;
esac
