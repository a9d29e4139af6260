"""clutch_common.local_delivery without ROS: a subscription that takes the bytes at the
publish (immediate, the recorder's) gets the messages a queued one gets, in the same order,
also those published from inside a served callback; and the DDS copies of local
publications are still dropped for it."""
from clutch_common.local_delivery import LocalDelivery


class FakePublisher:
    """The rclpy publisher the delivery wraps: its topic, type, QoS and DDS publishes."""

    def __init__(self, topic, subscribers):
        self.topic_name, self.msg_type, self.qos_profile = topic, bytes, None
        self.subscribers = subscribers
        self.sent = []

    def get_subscription_count(self):
        return self.subscribers

    def publish(self, data):
        self.sent.append(data)


def test_an_immediate_subscription_gets_what_a_queued_one_gets_in_publication_order():
    delivery = LocalDelivery(lambda publisher_qos, subscription_qos: True)
    queued, immediate = [], []
    delivery.subscribe('/answer', bytes, None, queued.append)
    delivery.subscribe('/answer', bytes, None, immediate.append, immediate=True)
    delivery.subscribe('/question', bytes, None, queued.append)
    delivery.subscribe('/question', bytes, None, immediate.append, immediate=True)
    answers = delivery.publisher(lambda matched: FakePublisher('/answer', 2))
    questions = delivery.publisher(lambda matched: FakePublisher('/question', 2))
    # a node answers every question from its queued callback (as the thermal node does)
    delivery.subscribe('/question', bytes, None, lambda data: answers.publish(b'answer to ' + data))
    for k in range(3):
        questions.publish(b'q%d' % k)
    delivery.drain()
    assert immediate == queued == [b'q0', b'q1', b'q2', b'answer to q0', b'answer to q1',
                                   b'answer to q2']


def test_the_dds_copy_of_a_local_publication_is_dropped_for_an_immediate_subscription():
    delivery = LocalDelivery(lambda publisher_qos, subscription_qos: True)
    got = []
    sink = delivery.subscribe('/t', bytes, None, got.append, immediate=True)
    publisher = delivery.publisher(lambda matched: FakePublisher('/t', 2))   # one outside
    assert publisher.remote
    publisher.publish(b'local')
    from_dds = delivery.dds_callback(sink)
    from_dds(b'local')              # the DDS copy of what was delivered locally
    from_dds(b'other process')
    assert got == [b'local', b'other process'] and publisher.publisher.sent == [b'local']
