"""The start gate of a node's first message: wait until its subscribers have matched.

A DDS match is two-sided and the subscriber's side lags the publisher's: what a publisher
sends before a subscriber of the graph has matched it, that subscriber never gets. So the
dynamics node (before t = 0), the profile player (before its first command) and the bag
player (before its first message) hold back until
- every subscription the graph knows of on their topics, QoS-compatible with the
  publisher, has matched it;
- every node they are told to wait for (`wait_for`: names in the node's own namespace,
  or fully qualified, `/rig1/recorder`) subscribes to one of those topics;
and then, for the nodes that settle, until that has held for a settle time - where a
subscriber outside the process has matched: a subscription of the same process (the
composed suite's, served by clutch_common.local_delivery) matches within the participant and
gets every message from the first, so a gate whose matched subscribers are all in-process
opens at once.
The policy around the gate (time-outs, what else a node waits for) stays the node's.
"""
import time

from clutch_common.local_delivery import LocalPublisher
from clutch_common.qos import compatible
from clutch_common.stamps import NS_PER_S


def node_names(text):
    """The node names of a comma-separated parameter ('' = none)."""
    return [name.strip() for name in text.split(',') if name.strip()]


class StartGate:
    """The gate over publishers of node (module doc)."""

    def __init__(self, node, publishers, wait_for=()):
        self.node = node
        self.publishers = [publisher for publisher in publishers if publisher is not None]
        self.wait_for = list(wait_for)
        self._since_ns = None          # steady clock since which the condition held

    def unmatched(self):
        """What keeps the gate closed ([] when nothing): topics with a known, QoS-compatible
        subscriber not matched yet, and nodes of wait_for with no subscription to any topic."""
        unmatched, seen = [], set()
        own = self.node.get_namespace().rstrip('/')
        for publisher in self.publishers:
            known = [info for info in self.node.get_subscriptions_info_by_topic(publisher.topic_name)
                     if compatible(publisher.qos_profile, info.qos_profile)]
            for info in known:
                namespace = info.node_namespace.rstrip('/')
                seen.add(f'{namespace}/{info.node_name}')
                if namespace == own:
                    seen.add(info.node_name)
            if publisher.get_subscription_count() < len(known):
                unmatched.append(f'{publisher.topic_name} (not matched yet)')
        unmatched += [f'{name} (not subscribed)' for name in self.wait_for if name not in seen]
        return unmatched

    def subscribed(self):
        """True when every publisher has at least one matched subscriber."""
        return all(publisher.get_subscription_count() >= 1 for publisher in self.publishers)

    def any_subscribed(self):
        return any(publisher.get_subscription_count() >= 1 for publisher in self.publishers)

    def outside_matched(self):
        """True when a subscriber outside this process has matched a publisher of the gate:
        a LocalPublisher tells (matched_outside); every match of a plain rclpy publisher is."""
        return any(publisher.matched_outside() if isinstance(publisher, LocalPublisher)
                   else publisher.get_subscription_count() > 0
                   for publisher in self.publishers)

    def held(self, condition, settle_s):
        """True once condition has held (call after call) for settle_s [s, steady clock],
        or at once while no subscriber outside the process has matched (module doc)."""
        if not condition:
            self._since_ns = None
            return False
        if not self.outside_matched():
            return True
        now = time.monotonic_ns()
        if self._since_ns is None:
            self._since_ns = now
        return now - self._since_ns >= settle_s * NS_PER_S

    def reset(self):
        """Close the gate again (a new session: wait for its subscribers anew)."""
        self._since_ns = None
