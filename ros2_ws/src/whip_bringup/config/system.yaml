# The system's nodes, one process each: read by launch/whip.launch.py and by `whip up`.
# parameters: the node's file in this package's config/; lockstep: the plant/controller
# pair that alternates tick by tick (`whip up --lockstep-cpu` pins these to one CPU);
# managed: a lifecycle node, configured and activated after it starts; optional: started
# only when asked for (`whip up --mocap`, `ros2 launch ... mocap:=true`); nice: its niceness,
# a sensor's driver that yields the CPU to the control loop beside it.
nodes:
  - name: whip_plant
    package: whip_sim
    executable: plant_node
    parameters: whip_plant.yaml
    lockstep: true
    managed: true
  - name: impedance_controller
    package: whip_controller
    executable: impedance_controller
    parameters: impedance_controller.yaml
    lockstep: true
    managed: true
  - name: whip_optimizer
    package: whip_optimizer
    executable: optimiser_node
    parameters: whip_optimizer.yaml
    lockstep: false
    managed: false
  - name: whip_mocap
    package: whip_mocap
    executable: mocap_node
    parameters: whip_mocap.yaml
    lockstep: false
    managed: false
    optional: true
    nice: 10
# Respawn (`whip up --respawn`, `ros2 launch ... respawn:=true`): a node that dies is started
# again after `delay` s, and the optimiser waits `restart_timeout` s for it before it ends
# its search (its restart_timeout parameter, 0 without respawn).
respawn:
  delay: 1.0
  restart_timeout: 30.0
