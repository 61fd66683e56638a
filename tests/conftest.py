import os
import random

import pytest


@pytest.fixture(scope='module')
def isolated_ros_domain():
    """A ROS domain of this test module's own, discovery limited to this machine."""
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ['ROS_DOMAIN_ID'] = str(random.Random(os.getpid()).randint(1, 200))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    yield os.environ['ROS_DOMAIN_ID']
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
