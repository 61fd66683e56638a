# The whip system as an image: the pinned wheels of requirements.txt in a venv (ROS 2 Jazzy
# from PyPI, MuJoCo, NLopt ...), the colcon-built workspace, a non-root user. Built by
#   scripts/docker-build.sh            (make docker; what the test suite builds)
# from a build context that script makes: the repository's files, and the machine's CA
# bundle and pip configuration in context/ for the pip step alone (they stay in the build
# stage: the final image is made from its results, never from those files).
#
# BASE_IMAGE: debian:bookworm-slim by default (scripts/docker-base.sh makes it locally
# with debootstrap where no registry can be reached). For a full ROS install instead, see
# docker/Dockerfile.ros (FROM ros:jazzy-ros-base-noble, rosdep, ros2 run).
ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BASE_IMAGE} AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1
# Python 3.11 and what colcon needs to build whip_msgs (CMake, a C++ compiler).
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 python3-venv python3-dev \
        cmake g++ make ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/whip
# The venv first: it changes only with requirements.txt.
COPY requirements.txt ./
COPY scripts/setup_venv.sh scripts/
COPY docker/context/ /tmp/context/
RUN PIP_CERT=$(ls /tmp/context/ca-bundle.crt 2>/dev/null || true) \
    PIP_CONFIG_FILE=$(ls /tmp/context/pip.conf 2>/dev/null || echo /dev/null) \
    WHIP_NO_APT=1 bash scripts/setup_venv.sh
# The interfaces next (CMake, the slow part), then the Python packages: a change to the
# project's Python source rebuilds from here, in seconds.
COPY scripts/build_workspace.sh scripts/env.sh scripts/whip scripts/
COPY ros2_ws/src/whip_msgs ros2_ws/src/whip_msgs
RUN bash scripts/build_workspace.sh
COPY ros2_ws/src ros2_ws/src
RUN bash scripts/build_workspace.sh

FROM ${BASE_IMAGE}
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 libosmesa6 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --shell /bin/bash --uid 1000 whip \
    && mkdir -p /home/whip/runs && chown whip:whip /home/whip/runs
WORKDIR /home/whip
ENV WHIP_IMAGE=1 WHIP_ROOT=/home/whip
ENTRYPOINT ["/opt/whip/docker/entrypoint.sh"]
CMD ["whip", "--help"]
# The venv (~1.3 GB) first, the workspace (a few MB, what a source change rebuilds) last.
COPY --from=build /opt/whip/.venv /opt/whip/.venv
COPY docker/entrypoint.sh docker/healthcheck.sh /opt/whip/docker/
COPY --from=build /opt/whip/scripts/env.sh /opt/whip/scripts/whip /opt/whip/scripts/
COPY --from=build /opt/whip/ros2_ws/install /opt/whip/ros2_ws/install
USER 1000:1000
