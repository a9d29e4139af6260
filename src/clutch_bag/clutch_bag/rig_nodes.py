"""Which nodes a message of the shared ROS topics speaks for, and whose rig a node is in.

/diagnostics, /rosout and /parameter_events are shared by every node of a domain, so two
rigs in namespaces (/rig1, /rig2) publish onto the same three topics. Each message names
its node: a DiagnosticStatus by its name (``/rig1/dynamics_node: driveline``, the suite's
nodes name their statuses by their fully qualified node name), a Log by its logger name
(``rig1.dynamics_node``, the node's namespace and name joined by dots), a ParameterEvent
by its ``node`` field. A namespaced recorder keeps a message of these topics when one of
the nodes it names is in its namespace, or when it names no node it can place (a status
named without a leading ``/``, as diagnostic_updater names them: it cannot tell whose it
is, so it keeps it). No rclpy here: the recorder and ``inspect`` both use it.
"""

#: the shared topics and the type each carries
SHARED_TOPICS = {'/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
                 '/rosout': 'rcl_interfaces/msg/Log',
                 '/parameter_events': 'rcl_interfaces/msg/ParameterEvent'}


def status_node(status_name):
    """The fully qualified node of a DiagnosticStatus name ('' when it names none)."""
    node = status_name.split(':', 1)[0].strip()
    return node if node.startswith('/') else ''


def logger_node(logger_name):
    """The fully qualified node of a logger name (``rig1.dynamics_node`` → /rig1/dynamics_node)."""
    return '/' + logger_name.replace('.', '/') if logger_name else ''


def message_nodes(topic, message):
    """The nodes ('' for one it cannot place) a decoded message of a shared topic names."""
    if topic == '/diagnostics':
        return [status_node(status.name) for status in message.status]
    if topic == '/rosout':
        return [logger_node(message.name)]
    if topic == '/parameter_events':
        return [message.node]
    return []


def in_namespace(node, namespace):
    """True when the fully qualified node lives in namespace or below it."""
    return node.startswith(namespace.rstrip('/') + '/')


def belongs_to(topic, message, namespace):
    """Whether a namespaced recorder keeps this message of a shared topic (module doc)."""
    nodes = message_nodes(topic, message)
    return not nodes or any(not node or in_namespace(node, namespace) for node in nodes)
