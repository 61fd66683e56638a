# Parameters of the optimiser node.
/**/whip_optimizer:
  ros__parameters:
    episode_timeout: 300.0    # s of wall time one episode may take before a search fails
    restart_timeout: 0.0      # s a search waits for a plant or controller that died (respawn)
    planning_workers: 1       # processes a strike plans on (the same plans with any number)
    # Namespaces of plant/controller pairs that evaluate a CMA-ES generation in parallel
    # (nodes backend); [""] is the one pair beside the optimiser.
    worker_namespaces: [""]
