"""The ``offered_qos_profiles`` YAML string of an MCAP channel (rosbag2 v9 form), no rclpy."""
import yaml


def dump_profiles(profiles):
    """rosbag2 v9 dictionaries → the YAML string of an MCAP channel's metadata."""
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False).strip()


def load_profiles(text):
    """The offered profiles of a channel's metadata string (empty list if unreadable)."""
    try:
        loaded = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return [p for p in loaded if isinstance(p, dict)] if isinstance(loaded, list) else []
