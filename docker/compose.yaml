# Plant, controller and optimiser as separate containers on the host's network (DDS
# discovery as between processes of one machine), and a one-off `whip optimise` client.
#   docker compose -f docker/compose.yaml up -d plant controller optimiser
#   docker compose -f docker/compose.yaml run --rm optimise
# The lifecycle nodes start unconfigured: the `activate` service brings them to active.
x-whip: &whip
  image: whip:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  network_mode: host
  ipc: host
  environment:
    ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-0}"
  volumes:
    - ../runs:/home/whip/runs

services:
  plant:
    <<: *whip
    command: ["ros2", "run", "whip_sim", "plant_node", "--ros-args", "--params-file",
              "/opt/whip/ros2_ws/install/whip_bringup/share/whip_bringup/config/whip_plant.yaml"]
  controller:
    <<: *whip
    command: ["ros2", "run", "whip_controller", "impedance_controller", "--ros-args",
              "--params-file",
              "/opt/whip/ros2_ws/install/whip_bringup/share/whip_bringup/config/impedance_controller.yaml"]
  optimiser:
    <<: *whip
    command: ["ros2", "run", "whip_optimizer", "optimiser_node", "--ros-args", "--params-file",
              "/opt/whip/ros2_ws/install/whip_bringup/share/whip_bringup/config/whip_optimizer.yaml"]
  activate:
    <<: *whip
    restart: "no"
    depends_on: [plant, controller]
    command: ["bash", "-c", "for n in whip_plant impedance_controller; do ros2 lifecycle set /$$n configure && ros2 lifecycle set /$$n activate; done"]
  optimise:
    <<: *whip
    restart: "no"
    profiles: [client]
    command: ["ros2", "action", "send_goal", "--feedback", "/optimise",
              "whip_msgs/action/Optimise", "{target: 3}"]
