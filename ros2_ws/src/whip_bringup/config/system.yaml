# The system's nodes, one process each: read by launch/whip.launch.py and by `whip up`.
# parameters: the node's file in this package's config/; lockstep: the plant/controller
# pair that alternates tick by tick (`whip up --lockstep-cpu` pins these to one CPU);
# managed: a lifecycle node, configured and activated after it starts.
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
