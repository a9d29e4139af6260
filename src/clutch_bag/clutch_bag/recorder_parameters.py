"""The parameter table of the recorder (clutch_bag.recorder), without rclpy: the node
declares it, and the scenario loader (clutch_bringup.scenario) checks a scenario's recorder
block against it.
"""
from clutch_bag.mcap_file import COMPRESSIONS
from clutch_common.parameters import Parameter, ParameterTable

PARAMETERS = ParameterTable(
    Parameter('output', '', 'bag directory to create (must not exist); empty = '
              'bags/rosbag2_<timestamp> relative to the working directory'),
    Parameter('include_regex', '', 'record topics whose full name fully matches this regex; '
              "empty = the topics of this node's namespace and below, and /diagnostics, /rosout, "
              '/parameter_events (in the root namespace: every topic)', read_only=False),
    Parameter('exclude_regex', '', 'do not record topics in which this regex is found (empty: none)',
              read_only=False),
    Parameter('shared_topics', 'own', "in a namespace: 'own' keeps of /diagnostics, /rosout and "
              "/parameter_events only the statuses, log lines and parameter events of this "
              "namespace's nodes (another rig's are not recorded, and counted); 'all' records "
              'every message of them', choices=('own', 'all')),
    Parameter('discovery_period_s', 0.5, 'period of the graph polling for new topics [s]', 0.05, 60.0),
    Parameter('queue_depth', 0, 'subscription history depth per topic [messages]; 0 = keep all '
              '(bounded by the middleware resource limits): a starved moment drops nothing', 0, 100000),
    Parameter('chunk_size_bytes', 16384, 'MCAP chunk size [bytes]: a full chunk is written to '
              'disk (finishing one costs about 0.1 ms per 16 KiB); it bounds what a hard kill '
              'loses', 4096, 64 * 1024 * 1024),
    Parameter('flush_period_s', 1.0, 'write the chunk in progress at least this often [s]; bounds '
              'what a hard kill loses at low data rates', 0.05, 3600.0),
    Parameter('compression', 'none', 'MCAP chunk compression', choices=tuple(sorted(COMPRESSIONS))),
    Parameter('max_bag_duration_s', 0.0, 'split the bag: a file closes and the next one opens '
              'before a message more than this after the file\'s first one [s, log time]; '
              '0 = no split by duration', 0.0, 1e9),
    Parameter('max_bag_size_bytes', 0, 'split the bag: a file closes and the next one opens once '
              'it has this many bytes on disk (at least chunk_size_bytes; it ends up larger by '
              'its last chunk and its summary); 0 = no split by size', 0, 2**62),
)
