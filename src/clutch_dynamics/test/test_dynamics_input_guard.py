"""The clamp-load guard of the dynamics node (pure): one defined reaction per bad input,
never an exception, never a non-finite output."""
import math

import pytest
from hypothesis import given, settings, strategies as st

from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings, Reaction

MS = 1_000_000
SOURCE = 'profile_player'


def make_guard(**overrides):
    return ClampLoadGuard(GuardSettings(max_clamp_load_N=12000.0, **overrides))


def test_accepted_commands_take_effect_at_their_stamp_and_are_held():
    guard = make_guard()
    assert guard.offer(0, 0, 400.0, SOURCE) == Reaction.ACCEPTED
    assert guard.offer(0, 5 * MS, 900.0, SOURCE) == Reaction.ACCEPTED
    assert guard.held_at(0) == 400.0
    assert guard.held_at(4 * MS) == 400.0
    assert guard.held_at(5 * MS) == 900.0
    assert guard.held_at(50 * MS) == 900.0
    assert guard.holds_input_for(5 * MS) and not guard.holds_input_for(6 * MS)


def test_before_the_first_command_the_clutch_is_open():
    assert make_guard().command_at(0) == 0.0


def test_equal_stamps_the_later_command_wins():
    guard = make_guard()
    guard.offer(0, 1 * MS, 400.0, SOURCE)
    assert guard.offer(0, 1 * MS, 700.0, SOURCE) == Reaction.ACCEPTED
    assert guard.held_at(1 * MS) == 700.0


@pytest.mark.parametrize('load, reaction', [
    (math.nan, Reaction.NON_FINITE), (math.inf, Reaction.NON_FINITE),
    (-math.inf, Reaction.NON_FINITE), (-1.0, Reaction.NEGATIVE)])
def test_bad_values_are_rejected_and_the_last_good_value_is_held(load, reaction):
    guard = make_guard()
    guard.offer(0, 0, 3000.0, SOURCE)
    assert guard.offer(1 * MS, 1 * MS, load, SOURCE) == reaction
    assert guard.counts[reaction] == 1 and guard.rejected[reaction] == 1
    assert guard.command_at(1 * MS) == 3000.0
    assert 'rejected' in guard.last_message


def test_loads_above_the_maximum_are_clamped_to_it():
    guard = make_guard()
    assert guard.offer(0, 0, 50000.0, SOURCE) == Reaction.CLAMPED
    assert guard.command_at(0) == 12000.0
    assert guard.counts[Reaction.CLAMPED] == 1 and 'clamped' in guard.last_message


def test_out_of_order_old_and_future_stamps_are_rejected():
    guard = make_guard(stale_timeout_s=0.5, future_tolerance_s=0.2)
    guard.offer(1000 * MS, 1000 * MS, 1000.0, SOURCE)
    assert guard.offer(1000 * MS, 999 * MS, 2000.0, SOURCE) == Reaction.STALE      # out of order
    assert guard.offer(2000 * MS, 1499 * MS, 2000.0, SOURCE) == Reaction.STALE     # too old
    assert guard.offer(2000 * MS, 2201 * MS, 2000.0, SOURCE) == Reaction.FUTURE
    assert guard.offer(2000 * MS, 2200 * MS, 2500.0, SOURCE) == Reaction.ACCEPTED  # at the limit
    assert guard.counts[Reaction.STALE] == 2 and guard.counts[Reaction.FUTURE] == 1
    assert guard.held_at(2199 * MS) == 1000.0 and guard.held_at(2200 * MS) == 2500.0


def test_other_sources_are_ignored_until_control_is_handed_over():
    guard = make_guard()
    guard.offer(0, 0, 1000.0, SOURCE)
    assert guard.offer(1 * MS, 1 * MS, 9000.0, 'my_controller') == Reaction.WRONG_SOURCE
    assert "'my_controller'" in guard.last_message
    assert guard.command_at(1 * MS) == 1000.0
    guard.configure(GuardSettings(max_clamp_load_N=12000.0, accepted_source_id='my_controller'))
    assert guard.offer(2 * MS, 2 * MS, 9000.0, 'my_controller') == Reaction.ACCEPTED
    assert guard.offer(3 * MS, 3 * MS, 1.0, SOURCE) == Reaction.WRONG_SOURCE
    assert guard.command_at(3 * MS) == 9000.0
    guard.configure(GuardSettings(max_clamp_load_N=12000.0, accepted_source_id=''))   # anyone
    assert guard.offer(4 * MS, 4 * MS, 5.0, 'anyone') == Reaction.ACCEPTED


def test_silence_ramps_to_the_safe_load_at_the_ramp_rate_and_a_new_command_ends_it():
    guard = make_guard(input_timeout_s=0.1, safe_clamp_load_N=0.0, safe_ramp_rate_N_s=10000.0)
    guard.offer(0, 0, 5000.0, SOURCE)
    out = [guard.command_at(k * MS) for k in range(0, 800)]
    assert out[100] == 5000.0                  # 0.1 s of silence: still held
    assert out[101] == pytest.approx(4990.0)   # then 10 N per 1 ms period
    assert out[300] == pytest.approx(3000.0)
    assert out[600:] == [0.0] * 200            # at the safe value, not below
    steps = [a - b for a, b in zip(out[1:], out)]
    assert min(steps) >= -10.0 - 1e-9          # never a step
    assert guard.ramping
    # a new command stamped in the future: the ramp goes on until it takes effect
    guard = make_guard(input_timeout_s=0.1, safe_ramp_rate_N_s=10000.0)
    guard.offer(0, 0, 5000.0, SOURCE)
    for k in range(0, 201):
        guard.command_at(k * MS)
    assert guard.offer(201 * MS, 205 * MS, 7000.0, SOURCE) == Reaction.ACCEPTED
    assert guard.command_at(202 * MS) == pytest.approx(3980.0)
    assert guard.command_at(204 * MS) == pytest.approx(3960.0)
    assert guard.command_at(205 * MS) == 7000.0 and not guard.ramping


def test_every_silence_is_counted_with_the_longest_one():
    guard = make_guard(input_timeout_s=0.1)
    assert guard.silences == 0 and guard.longest_silence_ns(50 * MS) == 0
    for k in range(0, 1000):
        now = k * MS
        if k < 200 or 500 <= k < 600 or k >= 900:      # silent 0.2-0.5 s and 0.6-0.9 s
            guard.offer(now, now, 1000.0, SOURCE)
        guard.command_at(now)
    assert guard.silences == 2
    assert guard.longest_silence_ns(999 * MS) == 301 * MS   # from 0.199 s to 0.5 s
    assert guard.longest_silence_ns(2000 * MS) == 1001 * MS  # one going on counts too


def test_infinite_input_timeout_holds_forever():
    guard = make_guard(input_timeout_s=math.inf)
    guard.offer(0, 0, 5000.0, SOURCE)
    assert guard.command_at(10 ** 15) == 5000.0


@pytest.mark.parametrize('field, value', [
    ('max_clamp_load_N', math.nan), ('stale_timeout_s', 0.0), ('future_tolerance_s', -1.0),
    ('safe_ramp_rate_N_s', math.inf), ('input_timeout_s', 0.0), ('safe_clamp_load_N', 20000.0)])
def test_invalid_settings_are_refused_with_the_field_name(field, value):
    values = dict(max_clamp_load_N=12000.0)
    values[field] = value
    with pytest.raises(ValueError, match=field):
        ClampLoadGuard(GuardSettings(**values))


any_float = st.floats(allow_nan=True, allow_infinity=True)
any_stamp = st.integers(min_value=-2 ** 63, max_value=2 ** 63)
command = st.tuples(st.integers(0, 2000), any_stamp | st.integers(0, 3000 * MS), any_float,
                    st.sampled_from([SOURCE, '', 'other', '\x00', 'profile_player ']))


@settings(max_examples=300, deadline=None)
@given(st.lists(command, max_size=40))
def test_any_field_values_give_a_defined_reaction_and_finite_bounded_output(commands):
    guard = make_guard(input_timeout_s=0.05, stale_timeout_s=0.5, future_tolerance_s=0.5)
    now_ns = 0
    for advance_ms, stamp_ns, load, source in commands:
        now_ns += advance_ms * MS
        reaction = guard.offer(now_ns, stamp_ns, load, source)
        assert reaction in Reaction.ALL
        out = guard.command_at(now_ns)
        assert math.isfinite(out) and 0.0 <= out <= 12000.0
        if reaction in (Reaction.NON_FINITE, Reaction.NEGATIVE):
            assert not (math.isfinite(load) and load >= 0)
        if reaction == Reaction.WRONG_SOURCE:
            assert source != SOURCE
    assert sum(guard.counts.values()) == len(commands)


def test_driver_inputs_ride_with_the_clamp_load_and_a_bad_one_rejects_the_command():
    guard = ClampLoadGuard(GuardSettings(max_clamp_load_N=12000.0, accepted_source_id='',
                                         max_brake_torque_Nm=8000.0, input_timeout_s=math.inf))
    assert guard.offer(0, 0, 1000.0, 'x', None, 0.0) == Reaction.ACCEPTED
    assert guard.offer(0, 1, 2000.0, 'x', math.inf, 0.0) == Reaction.NON_FINITE
    assert guard.offer(0, 2, 2000.0, 'x', 100.0, math.nan) == Reaction.NON_FINITE
    assert guard.offer(0, 3, 2000.0, 'x', 100.0, -1.0) == Reaction.NEGATIVE
    assert guard.offer(0, 4, 2000.0, 'x', -40.0, 9000.0) == Reaction.CLAMPED
    assert 'max_brake_torque_Nm' in guard.last_message
    assert (guard.held_at(0), guard.held_driver) == (1000.0, (None, 0.0))
    assert (guard.held_at(4), guard.held_driver) == (2000.0, (-40.0, 8000.0))


def test_before_the_first_command_and_on_silence_the_throttle_closes_and_the_brake_holds():
    guard = make_guard(input_timeout_s=0.1, closed_throttle_Nm=-40.0)
    guard.command_at(0)
    assert guard.driver_at() == (-40.0, 0.0), 'no controller yet: throttle closed'
    guard.offer(MS, MS, 3000.0, SOURCE, 250.0, 1500.0)
    guard.command_at(MS)
    assert guard.driver_at() == (250.0, 1500.0)
    for k in range(2, 103):
        guard.command_at(k * MS)
    assert guard.ramping and guard.driver_at() == (-40.0, 1500.0), 'silent: throttle closed, brake held'
    guard.offer(103 * MS, 103 * MS, 3000.0, SOURCE, None, 0.0)
    guard.command_at(103 * MS)
    assert not guard.ramping and guard.driver_at() == (None, 0.0), 'the controller is back in charge'
    # without a closed-throttle value (the offline guard) nothing is substituted
    assert make_guard().driver_at() == (None, 0.0)
