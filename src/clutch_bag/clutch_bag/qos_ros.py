"""QoS profiles ↔ the rosbag2 metadata version 9 form (``offered_qos_profiles``).

Version 9 writes each policy by its lower-case name (``keep_last``, ``reliable``,
``volatile``, ``automatic``…) and each duration as ``{sec, nsec}``; an infinite duration
is ``{sec: 9223372036, nsec: 854775807}``. In the MCAP channel metadata the list is the
same YAML, dumped as one string (qos_yaml.py). Publisher endpoint QoS carries no history/depth
(``unknown`` / 0), as in bags written by ``ros2 bag record``.
"""
from rclpy.duration import Duration
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                       ReliabilityPolicy)

from clutch_common.stamps import NS_PER_S


def _duration_dict(duration):
    ns = duration.nanoseconds
    return {'sec': ns // NS_PER_S, 'nsec': ns % NS_PER_S}


def _duration(d):
    return Duration(nanoseconds=int(d['sec']) * NS_PER_S + int(d['nsec']))


def qos_to_dict(profile):
    """One rclpy ``QoSProfile`` → its rosbag2 v9 dictionary."""
    return {
        'history': HistoryPolicy(profile.history).name.lower(),
        'depth': int(profile.depth),
        'reliability': ReliabilityPolicy(profile.reliability).name.lower(),
        'durability': DurabilityPolicy(profile.durability).name.lower(),
        'deadline': _duration_dict(profile.deadline),
        'lifespan': _duration_dict(profile.lifespan),
        'liveliness': LivelinessPolicy(profile.liveliness).name.lower(),
        'liveliness_lease_duration': _duration_dict(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def _policy(enum, value, default):
    if isinstance(value, int):
        return enum(value)
    try:
        policy = enum[str(value).upper()]
    except KeyError:
        return default
    return default if policy.name in ('UNKNOWN', 'SYSTEM_DEFAULT') else policy


def playback_profile(profiles, depth):
    """The QoS to publish a recorded topic with, from its offered profiles (v8 or v9).

    Reliable / transient-local only if every recorded publisher offered it (what rosbag2's
    player does); history is keep-last ``depth`` since endpoint QoS does not record it.
    """
    profile = QoSProfile(depth=depth)
    if not profiles:
        return profile
    reliabilities = {_policy(ReliabilityPolicy, p.get('reliability'),
                             ReliabilityPolicy.RELIABLE) for p in profiles}
    durabilities = {_policy(DurabilityPolicy, p.get('durability'),
                            DurabilityPolicy.VOLATILE) for p in profiles}
    profile.reliability = (ReliabilityPolicy.RELIABLE
                           if reliabilities == {ReliabilityPolicy.RELIABLE}
                           else ReliabilityPolicy.BEST_EFFORT)
    profile.durability = (DurabilityPolicy.TRANSIENT_LOCAL
                          if durabilities == {DurabilityPolicy.TRANSIENT_LOCAL}
                          else DurabilityPolicy.VOLATILE)
    first = profiles[0]
    for key in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        value = first.get(key)
        if isinstance(value, dict) and 'sec' in value and 'nsec' in value:
            setattr(profile, key, _duration(value))
    return profile


def subscription_profile(endpoint_profiles, depth):
    """The QoS to record a topic with, compatible with every publisher offering it; history
    keep-last `depth`, or keep-all for depth 0."""
    profile = playback_profile([qos_to_dict(p) for p in endpoint_profiles], max(depth, 1))
    if depth == 0:
        profile.history = HistoryPolicy.KEEP_ALL
    return profile
