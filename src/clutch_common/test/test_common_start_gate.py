"""The one start gate (clutch_common.start_gate) of the dynamics node, the profile player and
the bag player: QoS-aware (a subscriber that can never match does not hold it closed),
namespace-aware (a waited-for name is of the node's own namespace unless fully qualified),
and settled (the condition must hold for the settle time, call after call). The graph is a
stand-in here; the nodes' own tests exercise the gate over DDS."""
import time
from types import SimpleNamespace

from rclpy.qos import QoSProfile, ReliabilityPolicy

from clutch_common.local_delivery import LocalDelivery
from clutch_common.start_gate import StartGate, node_names

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


class Publisher:
    def __init__(self, topic, matched=0, qos=RELIABLE):
        self.topic_name, self.qos_profile, self.matched = topic, qos, matched

    def get_subscription_count(self):
        return self.matched


class Graph:
    """A node's view of the graph: its namespace and the subscriptions per topic."""

    def __init__(self, namespace='/', **subscriptions):
        self.namespace, self.subscriptions = namespace, subscriptions

    def get_namespace(self):
        return self.namespace

    def get_subscriptions_info_by_topic(self, topic):
        return [SimpleNamespace(node_name=name, node_namespace=ns, qos_profile=qos)
                for name, ns, qos in self.subscriptions.get(topic.strip('/').replace('/', '_'), [])]


def test_node_names_of_a_parameter():
    assert node_names(' recorder, thermal_node ,,') == ['recorder', 'thermal_node']
    assert node_names('') == []


def test_a_known_subscriber_not_matched_yet_holds_the_gate():
    publisher = Publisher('/driveline_state', matched=0)
    gate = StartGate(Graph(driveline_state=[('recorder', '/', RELIABLE)]), [publisher])
    assert gate.unmatched() == ['/driveline_state (not matched yet)'] and not gate.subscribed()
    publisher.matched = 1
    assert gate.unmatched() == [] and gate.subscribed()


def test_a_subscriber_whose_qos_can_never_match_is_not_waited_for():
    # a RELIABLE subscriber of a BEST_EFFORT publisher never matches (DDS request-offered)
    publisher = Publisher('/clamp_load', matched=1, qos=BEST_EFFORT)
    gate = StartGate(Graph(clamp_load=[('dynamics_node', '/', BEST_EFFORT),
                                       ('strict_tool', '/', RELIABLE)]), [publisher])
    assert gate.unmatched() == []


def test_a_default_subscriber_as_the_graph_reports_it_is_waited_for():
    # the graph gives a default subscriber's deadline and liveliness lease as infinite, which
    # rclpy's qos_check_compatible takes for set ones (ERROR against a default publisher):
    # with that check no subscriber counted and a waited-for node never opened the gate
    from rclpy.duration import Infinite
    graph_profile = QoSProfile(depth=0, reliability=ReliabilityPolicy.RELIABLE,
                               deadline=Infinite, liveliness_lease_duration=Infinite)
    publisher = Publisher('/clamp_load', matched=0)
    gate = StartGate(Graph(clamp_load=[('dynamics_node', '/', graph_profile)]), [publisher],
                     ['dynamics_node'])
    assert gate.unmatched() == ['/clamp_load (not matched yet)']
    publisher.matched = 1
    assert gate.unmatched() == []


def test_a_waited_for_name_is_of_the_own_namespace_unless_fully_qualified():
    publisher = Publisher('/rig1/clamp_load', matched=1)
    other_rig = Graph('/rig1', rig1_clamp_load=[('dynamics_node', '/rig2', RELIABLE)])
    assert StartGate(other_rig, [publisher], ['dynamics_node']).unmatched() == \
        ['dynamics_node (not subscribed)']
    assert StartGate(other_rig, [publisher], ['/rig2/dynamics_node']).unmatched() == []
    own_rig = Graph('/rig1', rig1_clamp_load=[('dynamics_node', '/rig1', RELIABLE)])
    assert StartGate(own_rig, [publisher], ['dynamics_node']).unmatched() == []


def test_the_gate_opens_once_its_condition_has_held_for_the_settle_time():
    gate = StartGate(Graph(), [Publisher('/driveline_state', matched=1), None])
    assert len(gate.publishers) == 1         # None: a publisher the node does not have
    assert gate.held(True, 0.0)
    assert not gate.held(False, 0.0), 'a broken condition closes it'
    assert not gate.held(True, 0.05)
    time.sleep(0.06)
    assert gate.held(True, 0.05)
    gate.reset()
    assert not gate.held(True, 0.05), 'reset: the settle time starts again'


def test_in_process_subscribers_alone_need_no_settle_time():
    """A LocalPublisher's matches that its local subscriptions account for are in-process:
    the gate opens at once; one more match is a subscriber outside, and the settle counts."""
    delivery = LocalDelivery(lambda publisher_qos, subscription_qos: True)
    for _ in ('thermal_node', 'recorder'):        # two in-process subscribers
        delivery.subscribe('/driveline_state', bytes, RELIABLE, lambda data: None)
    dds = Publisher('/driveline_state', matched=2)
    dds.msg_type = bytes
    gate = StartGate(Graph(), [delivery.publisher(lambda matched: dds)])
    assert not gate.outside_matched() and gate.held(True, 10.0)
    dds.matched = 3
    assert gate.outside_matched() and not gate.held(True, 10.0)
    assert not StartGate(Graph(), [Publisher('/clamp_load', matched=0)]).held(False, 0.0)
