# Parameters of whip_optimizer: its declared defaults, written from its schema
# (whip_optimizer/optimiser_node.py) by `python -m whip_tools.interfaces_doc --write`; edit the schema.
/**/whip_optimizer:
  ros__parameters:
    # wall time (s) one episode may take before the search fails; applies from the next search
    episode_timeout: 300.0
    # wall time (s) a search waits for a plant or controller that died during an episode to come back and active (a respawn), then runs the episode again; 0: the search ends at once; applies from the next search
    restart_timeout: 0.0
    # namespaces of the plant and controller pairs of the nodes backend: episodes go to the first, a CMA-ES generation is spread over all ([""]: the pair beside this node); applies from the next search
    worker_namespaces: ['']
    # processes a strike plans on (a gradient's simulated episodes, the throws a whip is fitted to, side by side; the plans are the same with any number); applies from the next strike
    planning_workers: 1
