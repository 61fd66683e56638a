"""
Run inside the optimiser's network namespace by test_hosts.py: drive the system there.

Brings the plant and controller (in the other namespace, across the veth link) to active,
runs one episode and a short search through the optimise action, and prints one JSON line.
"""
import json
import sys
import time

from whip_common.movement import Movement
from whip_common.services import bring_to_active
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_msgs.action import Optimise
from whip_optimizer.node_episodes import NodeEpisodes
from whip_tools.ros_client import OptimiseGoal, ros_node

PERIOD = float(sys.argv[1])
BUDGET = int(sys.argv[2])

with ros_node('whip_netns_client') as node:
    for name in ('/whip_plant', '/impedance_controller'):
        bring_to_active(node, name, timeout_s=60.0)
    episodes = NodeEpisodes(node, control_period=PERIOD)
    movement = Movement.from_params(TABLE1[6])
    episodes.run(movement, target_position(6))                       # warm up
    start = time.perf_counter()
    episode = episodes.run(movement, target_position(6))
    seconds = time.perf_counter() - start
    goal = OptimiseGoal(node, Optimise.Goal(target=3, max_evaluations=BUDGET,
                                            control_period=PERIOD), server_timeout_s=60.0)
    result = goal.run(600.0)
    print(json.dumps({'episode': episode.as_dict(), 'episode_seconds': seconds,
                      'search': {'evaluations': result.evaluations,
                                 'params': list(result.params), 'l_star': result.l_star,
                                 'hit': result.hit, 'status': goal.status}}))
