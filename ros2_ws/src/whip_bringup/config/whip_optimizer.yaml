# Parameters of the optimiser node.
/**/whip_optimizer:
  ros__parameters:
    episode_timeout: 300.0    # s of wall time one episode may take before a search fails
    # Namespaces of plant/controller pairs that evaluate a CMA-ES generation in parallel
    # (nodes backend); [""] is the one pair beside the optimiser.
    worker_namespaces: [""]
