import os
import random

import pytest

# Domain ids above 101 map to UDP ports that clash with Linux's ephemeral range.
MAX_SAFE_DOMAIN_ID = 101


@pytest.fixture(scope='module')
def isolated_ros_domain():
    """Give a test module a ROS domain of its own, discovery limited to this machine.

    A ROS_DOMAIN_ID set by the caller (CI, a developer's shell) is kept; otherwise one is
    picked in 1..101 from the process id.
    """
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    if not saved['ROS_DOMAIN_ID']:
        domain = random.Random(os.getpid()).randint(1, MAX_SAFE_DOMAIN_ID)
        os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    yield os.environ['ROS_DOMAIN_ID']
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
