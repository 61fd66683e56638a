# The ament_flake8 check of this package, as `colcon test` runs it on a full ROS install.
# In a process of its own: flake8 forks its workers, and a fork of a process in which
# rclpy already runs threads (another test of the same session) can deadlock.
from pathlib import Path
import subprocess
import sys

import pytest


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    run = subprocess.run([sys.executable, '-m', 'ament_flake8.main',
                          str(Path(__file__).parents[1])], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
