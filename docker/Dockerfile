# The whip system on a full ROS 2 Jazzy install (Ubuntu 24.04), built the way a lab builds
# a workspace: rosdep installs the packages' declared keys, colcon builds, `ros2 run` and
# `ros2 launch` start the nodes. Build from the repository root:
#   docker build -f docker/Dockerfile -t whip:jazzy .
# The official image, by its Jazzy-on-noble tag (pin a digest for a lab deployment:
# `docker pull ros:jazzy-ros-base-noble` then build FROM ros:jazzy-ros-base-noble@sha256:...).
FROM ros:jazzy-ros-base-noble

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    PIP_NO_CACHE_DIR=1

# rosdep: the keys every package.xml declares (docker/rosdep-keys.yaml lists them). apt
# versions are those of the image's Jazzy snapshot (rosdep installs unpinned by design).
COPY ros2_ws/src /opt/whip/ros2_ws/src
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3-venv python3-pip \
    && rosdep update --rosdistro jazzy \
    && rosdep install --from-paths /opt/whip/ros2_ws/src --ignore-src -y --rosdistro jazzy \
    && rm -rf /var/lib/apt/lists/*

# The pip-only dependencies (no rosdep key at the needed versions) in a venv that sees the
# system's ROS Python packages: the versions are requirements.txt's pins, read from it.
COPY requirements.txt /opt/whip/requirements.txt
RUN python3 -m venv --system-site-packages /opt/whip/venv \
    && grep -E '^(mujoco|nlopt|cma|rosbags|mcap|scipy|ray)==' /opt/whip/requirements.txt > /tmp/pip-only.txt \
    && /opt/whip/venv/bin/pip install -r /tmp/pip-only.txt \
    && rm /tmp/pip-only.txt

WORKDIR /opt/whip/ros2_ws
RUN . /opt/ros/jazzy/setup.bash \
    && . /opt/whip/venv/bin/activate \
    && colcon build --event-handlers console_direct-

COPY docker/entrypoint.sh /opt/whip/entrypoint.sh
# uid 1001: noble images already have user "ubuntu" as 1000.
RUN useradd --create-home --shell /bin/bash --uid 1001 whip \
    && mkdir -p /home/whip/runs && chown whip:whip /home/whip/runs
USER 1001:1001
WORKDIR /home/whip
ENV WHIP_ROOT=/home/whip
ENTRYPOINT ["/opt/whip/entrypoint.sh"]
CMD ["bash"]
