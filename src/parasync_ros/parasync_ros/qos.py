"""parasync_core.topics QoS data → rclpy QoSProfile."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from parasync_core import topics


def profile(topic: str) -> QoSProfile:
    """The graph's QoS for ``topic`` (every publisher and subscriber uses the same profile)."""
    q = topics.QOS[topic]
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=q.depth,
        reliability=ReliabilityPolicy.RELIABLE if q.reliability == 'reliable' else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if q.durability == 'transient_local'
                    else DurabilityPolicy.VOLATILE))
