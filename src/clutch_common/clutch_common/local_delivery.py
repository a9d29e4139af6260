"""In-process delivery between the nodes of one process (no rclpy here).

The rclpy counterpart of rclcpp's intra-process communication, for the suite's per-period
topics, whose messages are CDR bytes (clutch_common.cdr). A message published by a node of
the process goes
- to the subscriptions of the nodes of the same process (same DDS participant, same topic
  and type, QoS compatible): handed over as the very bytes, queued and served by the spin
  loop (`drain`), in publication order, without a DDS round trip and without waking the
  executor;
- over DDS only when a subscriber outside the process has matched (the publisher's DDS
  match count exceeds the local subscriptions it serves; counted again at each of its
  matched events and when a local subscription comes or goes, not at every publish): every
  other process still gets every message, and with no one outside a publish costs nothing
  but the local hand-over.
A subscription that only stores what it gets (the recorder's: no publishing, no waiting)
may take the bytes at the publish itself (`immediate`) instead of from the queue: the same
messages in the same order (the queue is served in publication order), a queue round
trip less per message.
Each local subscription keeps its DDS subscription (the graph, `ros2 topic info` and the
match counts are those of separate processes) and through it receives what other
processes publish. When a local publisher also published to DDS, the copy that DDS then
delivers to the local subscription is dropped: it is recognised by its bytes, which the
subscription expects in publication order (`_Sink.expected`).

The bytes a subscriber gets are those it would get over DDS (the writers pad to Fast DDS's
alignment), so a composed suite records the same bags as separate processes.
"""
from collections import deque

#: at most this many locally delivered messages are remembered per subscription while
#: their DDS copies are on the way (the copies come within one publish; a bound, not a window)
MAX_EXPECTED = 1000


class _Sink:
    """A local subscription: the callback of the node, and the DDS copies to drop."""

    __slots__ = ('topic', 'msg_type', 'qos', 'callback', 'expected', 'immediate')

    def __init__(self, topic, msg_type, qos, callback, immediate=False):
        self.topic, self.msg_type, self.qos, self.callback = topic, msg_type, qos, callback
        self.expected = deque(maxlen=MAX_EXPECTED)
        self.immediate = immediate      # callback(bytes) at the publish, not from the queue

    def is_local_copy(self, data):
        """True (and forgotten) when data is the DDS copy of a message delivered locally."""
        expected = self.expected
        if not expected or data not in expected:
            return False
        while expected.popleft() != data:   # copies that never came are forgotten with it
            pass
        return True


class LocalPublisher:
    """Publishes CDR bytes to the process's local subscriptions and, when someone outside
    the process listens, over DDS (module doc). Other attributes are the rclpy publisher's."""

    __slots__ = ('publisher', 'sinks', 'remote', '_delivery')

    def __init__(self, delivery):
        self.publisher = None         # the rclpy publisher (set once it is created)
        self.sinks = []               # _Sink served locally (kept up to date by the delivery)
        self.remote = True            # a subscriber outside the process has matched
        self._delivery = delivery

    def publish(self, data):
        sinks = self.sinks
        if not sinks:
            self.publisher.publish(data)
            return
        if self.remote:
            self.publisher.publish(data)
            for sink in sinks:
                sink.expected.append(data)
        queue = self._delivery.queue
        for sink in sinks:
            if sink.immediate:
                sink.callback(data)
            else:
                queue.append((sink.callback, data))

    def matched_outside(self):
        """True when a subscriber outside the process has matched, counted now: more DDS
        matches than the local subscriptions served."""
        return self.publisher.get_subscription_count() > len(self.sinks)

    def recount(self, _matched_status=None):
        """Whether someone outside the process listens: the publisher's matched event, or a
        local subscription that came or went."""
        self.remote = self.matched_outside()

    def __getattr__(self, name):
        return getattr(self.publisher, name)


class LocalDelivery:
    """The local subscriptions and publishers of one DDS participant (one rclpy context),
    and the queue of messages handed over and not served yet.

    compatible(publisher_qos, subscription_qos) -> bool decides, as DDS matching does,
    whether a subscription gets a publisher's messages."""

    def __init__(self, compatible):
        self._compatible = compatible
        self._sinks = []
        self._publishers = []
        self.queue = deque()

    def _serves(self, publisher, sink):
        return (publisher.topic_name == sink.topic and publisher.msg_type is sink.msg_type
                and self._compatible(publisher.qos_profile, sink.qos))

    def publisher(self, create):
        """A LocalPublisher of CDR bytes over the rclpy publisher create(matched) makes
        (matched: the callback of its matched event)."""
        local = LocalPublisher(self)
        local.publisher = create(local.recount)
        local.sinks = [sink for sink in self._sinks if self._serves(local, sink)]
        local.recount()
        self._publishers.append(local)
        return local

    def remove_publisher(self, local):
        self._publishers.remove(local)

    def subscribe(self, topic, msg_type, qos, callback, immediate=False):
        """Serve callback(bytes) the local publications on topic (fully qualified name), from
        the queue, or with immediate at the publish (a callback that only stores the bytes:
        it must not publish); call recount(sink) once its DDS subscription exists."""
        sink = _Sink(topic, msg_type, qos, callback, immediate)
        self._sinks.append(sink)
        for local in self._publishers:
            if self._serves(local, sink):
                local.sinks.append(sink)
        return sink

    def recount(self, sink):
        """The publishers that serve sink count their outside subscribers again."""
        for local in self._publishers:
            if sink in local.sinks:
                local.recount()

    def unsubscribe(self, sink):
        self._sinks.remove(sink)
        for local in self._publishers:
            if sink in local.sinks:
                local.sinks.remove(sink)
                local.recount()

    def dds_callback(self, sink):
        """The callback of the sink's DDS subscription: what other processes publish, and
        not the DDS copies of local publications."""
        def dds_message_callback(data):
            if not sink.is_local_copy(data):
                sink.callback(data)
        return dds_message_callback

    @property
    def pending(self):
        return bool(self.queue)

    def drain(self, budget_ns=None, clock_ns=None):
        """Serve the queued messages in order (those their callbacks publish too), all of
        them, or until budget_ns [ns of clock_ns()] has been spent; returns how many."""
        queue, served = self.queue, 0
        end = None if budget_ns is None else clock_ns() + budget_ns
        while queue:
            callback, data = queue.popleft()
            callback(data)
            served += 1
            if end is not None and not served % 16 and clock_ns() >= end:
                break
        return served
