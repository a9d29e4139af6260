"""A bag as the input of a re-simulation: its commands by the one replay rule
(clutch_bag.recorded_commands), the scenario for the recorded run's duration, and the
profile the player would play of them (resimulate offline and --through-nodes)."""
from clutch_bag.recorded_commands import ReplayError, read_recorded_commands
from clutch_common.stamps import NS_PER_S
from clutch_driver_input.bag_profile import recorded_samples
from clutch_driver_input.profiles import recorded_profile


class ResimulationError(RuntimeError):
    """A bag that cannot be re-simulated (message for the user)."""


def replay(bag, s, source_id=''):
    """(RecordedCommands, scenario s for the recorded run's duration, its Profile) of a bag:
    the commands of source_id ('' = as the recorded node accepted) under the one replay rule."""
    try:
        recorded = read_recorded_commands(bag, source_id)
    except ReplayError as error:
        raise ResimulationError(str(error)) from None
    if recorded.end_ns is not None and recorded.end_ns > recorded.origin_ns:
        s = s.replace(duration_s=(recorded.end_ns - recorded.origin_ns) / NS_PER_S)
    return recorded, s, recorded_profile(bag, recorded_samples(bag, recorded))
