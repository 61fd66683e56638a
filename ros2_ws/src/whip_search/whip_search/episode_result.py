"""What one episode scored, from either path (no simulator here: the ROS client needs none)."""
from dataclasses import asdict, dataclass, field


def l_star(hit: bool, distance: float) -> float:
    """Return the study's objective: 0 for a hit, else the closest centre distance."""
    return 0.0 if hit else distance


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode scored, with its wall time and what produced it."""

    l_star: float
    hit: bool
    closest_node: int
    closest_time: float
    unstable: bool
    steps: int
    wall_s: float
    end_time: float = 0.0            # s: simulated time the physics ran to (see EpisodeResult.msg)
    dropped_messages: int = 0        # commands the plant dropped (nodes only)
    # Real-time mode only (the nodes' wall clock); 0 in lockstep and in-process.
    deadline_misses: int = 0
    longest_miss_run: int = 0
    latency_p50_us: float = 0.0
    latency_p99_us: float = 0.0
    latency_p999_us: float = 0.0
    latency_max_us: float = 0.0
    real_time_factor: float = 0.0
    physics_us: float = 0.0          # the plant's own time per tick (physics and the rest)
    publish_us: float = 0.0          # its time publishing a joint state, per tick
    # whip_common.episodes.PROVENANCE_KEYS: the plant and controller that produced it.
    provenance: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """Return the fields as a dict (the `--json` keys of `whip episode`)."""
        return asdict(self)
