"""parasync_core.topics QoS data → rclpy QoSProfile."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from parasync_core import topics

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE, 'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE, 'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}


def to_rclpy(qos: topics.Qos) -> QoSProfile:
    """A keep-last ``qos.depth`` profile with ``qos``'s reliability and durability (KeyError for others)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(qos.depth),
                      reliability=_RELIABILITY[qos.reliability], durability=_DURABILITY[qos.durability])


def profile(topic: str) -> QoSProfile:
    """The graph's QoS for ``topic`` (every publisher and subscriber uses the same profile)."""
    return to_rclpy(topics.QOS[topic])
