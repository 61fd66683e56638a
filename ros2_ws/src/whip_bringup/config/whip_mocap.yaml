# Parameters of whip_mocap: its declared defaults, written from its schema
# (whip_mocap/mocap_node.py) by `python -m whip_tools.interfaces_doc --write`; edit the schema.
/**/whip_mocap:
  ros__parameters:
    # the whip nodes (1: at the hand, 25: the tip) that carry a marker; applies from the next throw
    marker_nodes: [1, 5, 9, 13, 17, 21, 25]
    # camera frames per second of plant time, of the plant's whip_state at 1 kHz (the plant sends only the states they take at its camera_rate, which whip up --mocap sets to this default); applies from the next throw
    rate: 240.0
    # standard deviation of each coordinate (m); applies from the next throw
    noise_m: 0.001
    # wall time (s) a frame is delivered after the state it shows arrives; applies from the next throw
    latency_s: 0.005
    # chance that a marker is lost in a frame; applies from the next throw
    dropout: 0.02
    # a marker faster than this (m/s) blurs and is lost; applies from the next throw
    max_marker_speed: 15.0
    # the draws' seed (noise, dropouts); applies from the next throw
    seed: 1
    # the CPU the stand-in's threads run on (-1: the CPUs it started on); applies at once; whip up --realtime keeps it off the plant's CPU (what runs there between the plant's ticks slows the next tick's physics)
    cpu: -1
