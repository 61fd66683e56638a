"""The floors `whip bench` measures the system beside: two real processes, no physics."""
from whip_tools.floor import lockstep_floor


def test_the_lockstep_floor_answers_every_tick_of_an_episode(isolated_ros_domain):
    run = lockstep_floor(1e-3)
    assert run['ticks'] == 2100                  # 2.1 s at 1 ms, the first tick untimed
    assert 0 < run['per_tick_us'] * run['ticks'] <= run['wall_s'] * 1e6 * 1.0001
