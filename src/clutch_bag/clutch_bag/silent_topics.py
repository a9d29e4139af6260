"""Topics that went silent while the rest of the suite went on (no rclpy here).

The recorder counts the messages missing between two messages of a periodic topic
(clutch_bag.stamp_gaps), but not a topic that stops for good while its publisher is still
in the graph: a node hung, or a middleware path gone deaf (Fast DDS's shared-memory port of
the recorder replaced under a writer, clutch_common.fast_dds_profile: a bag lacked 13 s of
clutch_temperatures and its recorder said "no loss"). Such a topic is *silent*: its last
message was received more than SILENT_S before the newest message of any periodic topic
(so a suite that pauses as a whole, lockstep waiting or the end of a run, makes nobody
silent), and it still has a publisher. The recorder reports it on /diagnostics (WARN) and
at exit; how many messages it lacks nobody can know, so it is not counted as lost.
"""

SILENT_S = 2.0          # a periodic topic silent this long behind the others [s]


class SilentTopics:
    """Receive times of the periodic topics (module doc)."""

    __slots__ = ('last_ns',)

    def __init__(self):
        self.last_ns = {}           # topic -> log time of its last message [ns]

    def silent(self, publisher_count):
        """{topic: seconds it has been silent} of the silent topics; publisher_count(topic)
        gives the publishers the graph knows of."""
        if not self.last_ns:
            return {}
        newest = max(self.last_ns.values())
        return {topic: (newest - last) / 1e9 for topic, last in self.last_ns.items()
                if newest - last > SILENT_S * 1e9 and publisher_count(topic) > 0}
