"""foxglove_bridge: serve the live ROS graph to Foxglove on its WebSocket protocol.

Every topic of its namespace (like the recorder: ``include_regex`` / ``exclude_regex``,
new topics advertised as they appear) is a channel with ``cdr`` message encoding and its
``ros2msg`` schema (the full text the recorder writes into bags), served by the
`foxglove-sdk` WebSocket server (default ws://127.0.0.1:8765, this machine only unless
``host`` says otherwise) under both names of the protocol, ``foxglove.websocket.v1`` and
``foxglove.sdk.v1`` (the sdk accepts only the second: clutch_bag.subprotocol_front answers
to the first in front of it). The bridge subscribes to a ROS topic only while at least one
client is subscribed to its channel, and forwards the raw CDR bytes as received (never
re-encoded): with no client it costs the suite nothing but its graph polling. Each client
has its own queue of ``message_backlog_size`` messages in the server; a client that reads
slower than the data comes loses the oldest messages, and one that stops reading never
holds up the bridge or the nodes it listens to.

Open it in Foxglove: "Open connection" → Foxglove WebSocket → ws://127.0.0.1:8765, and
load the layout the package ships (share/clutch_bag/config/clutch_hil.foxglove-layout.json).

Run: ``install/clutch_bag/lib/clutch_bag/foxglove_bridge`` (``ros2 run clutch_bag foxglove_bridge``)
"""
import re
import sys
import threading
import time
from collections import defaultdict

import foxglove

from clutch_bag import qos_ros
from clutch_bag.graph_topics import NewTopics, TopicFilter, own_topics_regex
from clutch_bag.subprotocol_front import SDK_SUBPROTOCOL, SPEC_SUBPROTOCOL, SubprotocolFront
from clutch_common.node_main import SuiteNode, run_nodes
from clutch_common.parameters import Parameter, ParameterTable, StartupError

FOLLOW_CLIENTS_PERIOD_S = 0.05   # client (un)subscriptions reach ROS within this [s]
STOP_WAIT_S = 1.0                # at exit, wait this long for the clients' queues [s]
SERVING_LINE = re.compile(r'serving the graph on (ws://\S+) ')   # FoxgloveBridge's start line
PARAMETERS = ParameterTable(
    Parameter('host', '127.0.0.1', "address to serve on ('0.0.0.0': every interface; then "
              'anyone who reaches this machine sees the topics)'),
    Parameter('port', 8765, 'TCP port of the WebSocket server (0: any free port, logged)', 0, 65535),
    Parameter('include_regex', '', 'serve topics whose full name fully matches this regex; '
              "empty = the topics of this node's namespace and below, and /diagnostics, /rosout, "
              '/parameter_events (in the root namespace: every topic)'),
    Parameter('exclude_regex', '', 'do not serve topics in which this regex is found (empty: none)'),
    Parameter('discovery_period_s', 0.5, 'period of the graph polling for new topics [s]', 0.05, 60.0),
    Parameter('queue_depth', 100, 'ROS subscription history depth per served topic [messages]',
              1, 100000),
    Parameter('message_backlog_size', 1024, "messages queued per client; a slower client loses "
              'the oldest', 1, 1000000),
)


def served_url(log_text):
    """The ws:// address a bridge's log says it serves on, or None before that line: how a
    script finds the port the bridge got (port 0: any free one)."""
    found = SERVING_LINE.search(log_text)
    return found.group(1) if found else None


class ClientSubscriptions:
    """Which clients subscribe to which channel; told by the server's threads, read by the
    node's (foxglove.websocket.ServerListener)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._clients = defaultdict(set)       # channel id -> client ids

    def on_subscribe(self, client, channel):
        with self._lock:
            self._clients[channel.id].add(client.id)

    def on_unsubscribe(self, client, channel):
        with self._lock:
            self._clients[channel.id].discard(client.id)

    def wanted(self):
        """{channel id: number of subscribed clients} of channels with at least one."""
        with self._lock:
            return {channel: len(clients) for channel, clients in self._clients.items() if clients}


class FoxgloveBridge(SuiteNode):
    """Serves the graph's topics over the Foxglove WebSocket protocol; module docstring."""

    NODE_NAME = 'foxglove_bridge'
    PARAMETERS = PARAMETERS

    def __init__(self):
        super().__init__(self.NODE_NAME)
        p = PARAMETERS.declare(self)
        try:
            self.filter = TopicFilter(p['include_regex'] or own_topics_regex(self.get_namespace()),
                                      p['exclude_regex'])
        except ValueError as error:
            raise StartupError(str(error)) from None
        self.queue_depth = p['queue_depth']
        self.foxglove_context = foxglove.Context()
        self.client_subscriptions = ClientSubscriptions()
        # the sdk's server on a free loopback port, behind the front on the served address
        self.server = foxglove.start_server(
            name='clutch-hil', host='127.0.0.1', port=0, context=self.foxglove_context,
            server_listener=self.client_subscriptions, supported_encodings=['cdr'],
            message_backlog_size=p['message_backlog_size'])
        host = f"[{p['host']}]" if ':' in p['host'] else p['host']     # an IPv6 address
        try:
            self.front = SubprotocolFront(p['host'], p['port'], self.server.port)
        except OSError as error:       # address in use, unknown host
            self.server.stop()
            raise StartupError(f"cannot serve on ws://{host}:{p['port']}: {error}") from None
        self.channels = {}           # channel id -> (graph_topics.NewTopic, foxglove.Channel)
        self.forwarding = {}         # channel id -> ROS subscription while a client listens
        self.new_topics = NewTopics(self, self._ignore)
        self.create_housekeeping(p['discovery_period_s'], self.discover)
        self.create_housekeeping(FOLLOW_CLIENTS_PERIOD_S, self.follow_clients)
        self.get_logger().info(f'serving the graph on ws://{host}:{self.front.port} '
                               f'(Foxglove WebSocket protocol, {SPEC_SUBPROTOCOL} or {SDK_SUBPROTOCOL})')
        self.discover()

    def _ignore(self, topic, reason):
        self.get_logger().warning(f'not serving {topic}: {reason}')

    def discover(self):
        """A channel for every topic that appeared (advertised to connected clients)."""
        for new in self.new_topics.poll(self.filter):
            channel = foxglove.Channel(
                new.topic, message_encoding='cdr', context=self.foxglove_context,
                schema=foxglove.Schema(name=new.type_name, encoding='ros2msg',
                                       data=new.definition.encode()))
            self.channels[channel.id()] = (new, channel)

    def follow_clients(self):
        """Subscribe to the ROS topics clients want, and drop those nobody wants any more."""
        wanted = self.client_subscriptions.wanted()
        for channel_id in [c for c in self.forwarding if c not in wanted]:
            self.destroy_suite_subscription(self.forwarding.pop(channel_id))
            self.get_logger().info(f'{self.channels[channel_id][0].topic}: no client; not forwarding')
        for channel_id, count in wanted.items():
            if channel_id in self.forwarding or channel_id not in self.channels:
                continue
            new, channel = self.channels[channel_id]

            def forward(data, channel=channel):
                channel.log(data, log_time=time.time_ns())

            qos = qos_ros.subscription_profile([p.qos_profile for p in new.publishers],
                                               self.queue_depth)
            self.forwarding[channel_id] = self.create_suite_subscription(
                new.msg_type, new.topic, forward, qos)
            self.get_logger().info(f'{new.topic}: forwarding to {count} client(s)')

    def finish(self, reason):
        """Stop the server, waiting at most STOP_WAIT_S, then the front, which ends every
        connection: the sdk's stop() waits for every client's queue to go out, which never
        happens for a client that stopped reading (measured: it blocked the process's exit
        for good)."""
        stopping = threading.Thread(target=self.server.stop, name='foxglove server stop',
                                    daemon=True)
        stopping.start()
        stopping.join(STOP_WAIT_S)
        if stopping.is_alive():
            self.get_logger().warn(f'a Foxglove client did not take its last messages within '
                                   f'{STOP_WAIT_S} s; its connection is closed')
        self.front.close()


def main(args=None):
    return run_nodes([FoxgloveBridge], args, prog='foxglove_bridge', description=__doc__,
                     epilog='example: foxglove_bridge --ros-args -p port:=8765 '
                            "-p exclude_regex:='/rosout|/parameter_events'")


if __name__ == '__main__':
    sys.exit(main())
