"""The floors `whip bench` measures the system beside: two real processes, no physics."""
from sensor_msgs.msg import JointState
from whip_tools.floor import FLOOR_NAMESPACE, lockstep_floor
from whip_tools.ros_client import ros_node


def test_the_lockstep_floor_answers_every_tick_of_an_episode(isolated_ros_domain):
    run = lockstep_floor(1e-3)
    assert run['ticks'] == 2100                  # 2.1 s at 1 ms, the first tick untimed
    assert 0 < run['per_tick_us'] * run['ticks'] <= run['wall_s'] * 1e6 * 1.0001


def test_the_floor_keeps_to_its_namespace_beside_a_running_system(isolated_ros_domain):
    # `whip bench nodes` runs the floor while the system's controller listens on joint_states.
    heard, floors = [], []
    with ros_node('whip_test_system_side') as node:
        node.create_subscription(JointState, 'joint_states', heard.append, 10)
        node.create_subscription(JointState, f'/{FLOOR_NAMESPACE}/joint_states',
                                 floors.append, 10)
        # A 2.1 s floor run at 1 ms took about a second: on a busy machine its new
        # processes ended five runs in a row before they had discovered this node. A 10 s
        # run gives discovery a few seconds; run it again until this node hears it.
        for _ in range(3):
            run = lockstep_floor(1e-3, duration=10.0)
            assert run['ticks'] == 10_000
            if floors:
                break
    assert floors, 'no run of the floor was heard on its own topic'
    assert heard == []                           # and none on the system's
