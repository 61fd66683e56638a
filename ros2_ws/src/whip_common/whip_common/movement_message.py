"""A Movement to and from its whip_msgs/Movement message (what every node sends or reads)."""
from whip_msgs.msg import Movement as MovementMessage
from whip_msgs.msg import Submovement as SubmovementMessage

from .movement import check_part_counts, Movement


def to_message(movement: Movement, message: MovementMessage = None) -> MovementMessage:
    """Fill `message` (or a new one) with `movement`."""
    message = message if message is not None else MovementMessage()
    message.initial = list(movement.initial)
    message.final = list(movement.final)
    message.duration = movement.duration
    message.submovements = [SubmovementMessage(target=list(s.target), duration=s.duration,
                                               onset=s.onset) for s in movement.later]
    message.stiffness_scale = list(movement.stiffness_scale)
    return message


def from_message(message: MovementMessage) -> Movement:
    """Return the Movement a message carries; ValueError with the reason if it is malformed."""
    # Counted first: a peer's 100,000 submovements are not copied before they are refused.
    check_part_counts(len(message.submovements), len(message.stiffness_scale))
    return Movement.from_parts(message.initial, message.final, message.duration,
                               [(s.target, s.duration, s.onset) for s in message.submovements],
                               message.stiffness_scale)
