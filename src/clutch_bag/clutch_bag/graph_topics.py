"""Which topics of the ROS graph a node takes (the recorder, the Foxglove bridge), and
the ones that appeared since it last looked.

A topic is taken when its full name fully matches ``include`` and ``exclude`` is not found
in it; the default ``include`` is the node's own namespace and below plus the shared ROS
topics (/diagnostics, /rosout, /parameter_events), or every topic in the root namespace.
A topic is offered once, when it has exactly one type, at least one publisher (whose
QoS the subscription must match), and its type's definition and Python class are installed.
"""
import importlib
import re
from typing import NamedTuple

from clutch_bag import schemas


def compile_regex(pattern, name):
    try:
        return re.compile(pattern)
    except re.error as error:
        raise ValueError(f'{name} {pattern!r} is not a valid regular expression: {error}')


class TopicFilter:
    """Topics to take: full match of ``include`` and no search match of ``exclude``."""

    def __init__(self, include='.*', exclude=''):
        self.include = compile_regex(include, 'include_regex')
        self.exclude = compile_regex(exclude, 'exclude_regex') if exclude else None

    def accepts(self, topic):
        return bool(self.include.fullmatch(topic)) and not (
            self.exclude and self.exclude.search(topic))


def own_topics_regex(namespace):
    """The default include regex of a node in `namespace`."""
    namespace = namespace.rstrip('/')
    if not namespace:
        return '.*'
    return f'{re.escape(namespace)}/.*|/diagnostics|/rosout|/parameter_events'


def message_class(type_name):
    """The Python message class of ``pkg/msg/Type`` (raises ImportError/AttributeError)."""
    package, _, type_short = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), type_short)


class NewTopic(NamedTuple):
    topic: str
    type_name: str
    msg_type: type            # the Python message class (for a raw subscription)
    definition: str           # the full ros2msg schema text (clutch_bag.schemas)
    publishers: list          # their endpoint info (QoS)


class NewTopics:
    """The graph's topics a node has not taken yet. Cheap when nothing changed (it runs
    every discovery period in the process of a realtime suite): the topic list is compared
    with the last one and only looked into when it differs, or while an accepted topic
    still waits for its first publisher."""

    def __init__(self, node, on_ignored):
        self.node = node
        self.on_ignored = on_ignored      # on_ignored(topic, reason): reported once per topic
        self.taken = set()
        self.ignored = set()
        self.topics_seen, self.waiting_for_publisher = frozenset(), False

    def poll(self, topic_filter):
        """[NewTopic] that appeared and are accepted; each topic is returned once (it counts
        as taken), and a topic whose type is not installed is ignored (reported once)."""
        topics = self.node.get_topic_names_and_types()
        names = frozenset(topic for topic, _ in topics)
        if names == self.topics_seen and not self.waiting_for_publisher:
            return []
        self.topics_seen, self.waiting_for_publisher = names, False
        found = []
        for topic, types in topics:
            if topic in self.taken or topic in self.ignored or not topic_filter.accepts(topic):
                continue
            if len(types) != 1:
                self.ignore(topic, f'more than one type on the topic: {types}')
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                self.waiting_for_publisher = True   # its publisher's QoS decides ours
                continue
            self.taken.add(topic)
            try:
                definition = schemas.full_definition(types[0])
                msg_type = message_class(types[0])
            except (schemas.SchemaError, ImportError, AttributeError, ValueError) as error:
                self.ignore(topic, f'type {types[0]} unavailable: {error}')
                continue
            found.append(NewTopic(topic, types[0], msg_type, definition, publishers))
        return found

    def ignore(self, topic, reason):
        if topic not in self.ignored:
            self.ignored.add(topic)
            self.on_ignored(topic, reason)
