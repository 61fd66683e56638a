cmake_minimum_required(VERSION 3.8)
project(whip_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Movement.msg"
  "msg/Submovement.msg"
  "msg/TorqueCommand.msg"
  "msg/WhipState.msg"
  "msg/EpisodeResult.msg"
  "msg/OptimiseProgress.msg"
  "msg/TargetResult.msg"
  "srv/SetMovement.srv"
  "srv/RunEpisode.srv"
  "srv/Optimise.srv"
  "action/Optimise.action"
  "action/Campaign.action"
  "action/Strike.action"
  DEPENDENCIES std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
