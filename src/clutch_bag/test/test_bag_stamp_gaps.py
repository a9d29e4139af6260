"""The recorder's count of messages missing from a grid-stamped topic (pure)."""
import pytest

from clutch_bag.stamp_gaps import StampGrid, has_header_first
from clutch_common import cdr

MS = 1_000_000


def grid(stamps_ns):
    counter = StampGrid()
    for stamp in stamps_ns:
        counter.add(cdr.write_clamp_load(stamp, 100.0, 0.0, 'player'))
    return counter


@pytest.mark.parametrize('stamps, missing', [
    ([k * MS for k in range(100)], 0),
    ([k * MS for k in range(100) if k not in (3, 50, 51, 52)], 4),
    ([0, 2 * MS] + [k * MS for k in range(3, 10)], 1),         # a gap first: the grid is found later
    ([5 * MS], 0), ([], 0),
])
def test_gaps_on_the_grid_are_counted(stamps, missing):
    assert grid(stamps).missing == missing


@pytest.mark.parametrize('stamps', [
    [0, MS, 2 * MS, 3 * MS + 17],           # stamps from a clock: not a grid
    [0, MS, 2 * MS, MS, 3 * MS],            # two publishers / out of order
    [0, 2 * MS, 4 * MS, 5 * MS, 8 * MS + 500_000],
])
def test_a_topic_off_the_grid_counts_nothing(stamps):
    assert grid(stamps).missing == 0 and not grid(stamps).on_grid


def test_malformed_bytes_take_the_topic_off_the_grid():
    counter = StampGrid()
    counter.add(b'\x00\x01\x00\x00\x01')
    assert not counter.on_grid and counter.missing == 0


def test_header_first_definitions():
    assert has_header_first('# a comment\n\nstd_msgs/Header header\nfloat64 x\n')
    assert has_header_first('Header header  # stamp\n')
    assert not has_header_first('builtin_interfaces/Time clock\n')
    assert not has_header_first('')
    # constants are no fields: ClutchContact's states come before its header
    assert has_header_first('uint8 STATE_OPEN=0\nuint8 STATE_LOCKED=2  # locked\nstd_msgs/Header header\n')
    assert not has_header_first('string NAME="a=b"\nfloat64 x\n')


def test_every_suite_topic_with_a_header_is_on_the_grid_count():
    """The four periodic topics of the suite, from their installed definitions."""
    from clutch_bag import schemas
    for type_name in ('ClampLoad', 'ClutchContact', 'ClutchTemperatures', 'DrivelineState'):
        assert has_header_first(schemas.full_definition(f'clutch_msgs/msg/{type_name}')), type_name
