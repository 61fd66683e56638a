"""The answer loop's stage times: means and 99th percentiles, as the controller reports them."""
import math
import random
import threading

from whip_common.timing import StageTimes


def test_a_summary_gives_each_stages_mean_and_its_99th_percentile_sample():
    rng = random.Random(7)
    times = StageTimes(('take', 'law'))
    takes = [rng.expovariate(2e4) for _ in range(1001)]
    for value in takes:
        times.record('take', value)
        times.record('law', 2 * value)
    ordered = sorted(takes)
    p99 = ordered[math.ceil(0.99 * len(ordered)) - 1]     # the least with 99% at or below
    summary = times.summary()
    assert times.count == 1001
    assert summary['take_p99_us'] == p99 * 1e6 and summary['law_p99_us'] == 2 * p99 * 1e6
    assert math.isclose(summary['take_mean_us'], sum(takes) / len(takes) * 1e6, rel_tol=1e-12)
    times.record('take', 1.0)                   # it goes on recording after a summary
    assert times.summary()['take_p99_us'] > p99 * 1e6


def test_cleared_stage_times_start_again_from_no_samples():
    times = StageTimes(('take',))
    times.record('take', 0.5)
    times.clear()
    assert times.count == 0 and times.summary() == {'take_mean_us': 0.0, 'take_p99_us': 0.0}
    times.record('take', 2e-6)
    assert times.summary() == {'take_mean_us': 2.0, 'take_p99_us': 2.0}


def test_summaries_in_one_thread_leave_another_threads_recording_alone():
    # The controller summarises in its executor's thread while its answer loop records.
    times, failures = StageTimes(('take',)), []

    def record():
        try:
            for _ in range(200_000):
                times.record('take', 1e-5)
        except BufferError as error:       # an array resized while a summary reads it
            failures.append(error)
    recorder = threading.Thread(target=record)
    recorder.start()
    while recorder.is_alive():
        times.summary()
    recorder.join()
    assert failures == [] and times.count == 200_000
