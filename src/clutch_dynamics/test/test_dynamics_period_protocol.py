"""The period protocol without ROS: which inputs period k uses and when it may be computed
(lockstep waits, thermal coupling blocks, stale / future / off-grid temperatures, the
thermal-loss fallback and re-coupling; realtime deadlines, catch-up and lateness)."""
import math

import pytest

from clutch_dynamics.input_guard import ClampLoadGuard, GuardSettings
from clutch_dynamics.period_protocol import (CouplingSettings, LockstepCoupling,
                                             RealtimeCoupling)

P = 1_000_000                   # 1 ms period [ns]
S = 1_000_000_000               # 1 s [ns]


def guard(**settings):
    return ClampLoadGuard(GuardSettings(max_clamp_load_N=12000.0, accepted_source_id='',
                                        input_timeout_s=math.inf, **settings))


def lockstep(coupling_periods=1, **settings):
    coupling = LockstepCoupling(CouplingSettings(period_ns=P, coupling_periods=coupling_periods,
                                                 **settings), guard())
    coupling.start(0)
    return coupling


def test_a_period_waits_for_a_command_stamped_at_or_after_its_start_then_for_its_temperature():
    c = lockstep()
    assert c.waiting_for().startswith('clamp_load') and c.next_period(0) is None
    c.offer_clamp_load(0, 500.0, 'x')
    assert c.waiting_for() == 'clutch_temperatures stamped 0.0 s'
    assert c.offer_temperature(0, 21.5) == ''
    inputs = c.next_period(0)
    assert (inputs.k, inputs.t_end_ns, inputs.clamp_load_N, inputs.lining_temperature_C) == \
        (0, P, 500.0, 21.5)
    assert c.next_period(0) is None and c.waiting_for().startswith('clamp_load')


def test_the_command_in_force_is_the_newest_stamped_at_or_before_the_period_start():
    c = lockstep(thermal_coupling=False)
    for stamp, load in ((0, 100.0), (P // 2, 200.0), (P, 300.0), (2 * P, 400.0)):
        c.offer_clamp_load(stamp, load, 'x')
    loads = [c.next_period(0).clamp_load_N for _ in range(3)]
    assert loads == [100.0, 300.0, 400.0]
    assert c.next_period(0) is None           # period 3 needs a command stamped >= 3 ms


def test_a_coupling_block_holds_the_temperature_stamped_at_its_start():
    c = lockstep(coupling_periods=3)
    for k in range(7):
        c.offer_clamp_load(k * P, 1000.0, 'x')
    c.offer_temperature(0, 20.0)
    taken = []
    while (inputs := c.next_period(0)) is not None:
        taken.append(inputs.lining_temperature_C)
        c.offer_temperature(inputs.t_end_ns, 30.0 + inputs.k)    # the thermal node answers
    # block 0 (periods 0-2) at 20; block 1 (3-5) at the temperature stamped 3 ms (period 2's
    # answer); period 6 needs the one stamped 6 ms
    assert taken == [20.0, 20.0, 20.0, 32.0, 32.0, 32.0, 35.0]
    assert c.temperature_counts['stale'] == 0, 'answers inside a block are not stale'


def test_temperatures_off_the_grid_ahead_of_the_tolerance_or_for_a_passed_block_are_counted():
    c = lockstep(future_tolerance_ns=10 * P)
    c.offer_clamp_load(5 * P, 0.0, 'x')
    assert c.offer_temperature(P // 3, 20.0) == 'off_grid'
    assert c.offer_temperature(11 * P, 20.0) == 'future'
    assert c.offer_temperature(0, 20.0) == ''
    c.next_period(0)
    assert c.offer_temperature(0, 20.0) == 'stale'
    assert c.offer_temperature(P, float('nan')) == 'rejected'
    assert c.next_period(0).lining_temperature_C == 20.0, 'a NaN answer holds the last temperature'
    assert {k: v for k, v in c.temperature_counts.items() if v} == {
        'received': 5, 'off_grid': 1, 'future': 1, 'stale': 1, 'rejected': 1}


def test_a_silent_thermal_node_is_given_up_after_the_wall_clock_timeout_and_coupled_again():
    c = lockstep(thermal_wait_timeout_ns=2 * S, temperature_timeout_ns=2 * P)
    c.offer_clamp_load(10 * P, 0.0, 'x')
    c.offer_temperature(0, 40.0)
    c.next_period(wall_ns=0)
    assert c.next_period(wall_ns=S) is None
    assert not c.thermal_wait_expired(wall_ns=2 * S)
    assert c.thermal_wait_expired(wall_ns=2 * S + 1) and not c.thermal_wait_expired(3 * S)
    held = [c.next_period(3 * S).lining_temperature_C for _ in range(3)]
    assert held == [40.0, 40.0, 20.0], 'held for temperature_timeout of simulated time, then default'
    assert 'default' in c.temperature_source
    c.offer_temperature(4 * P, 41.0)          # it answers again: coupled again
    assert c.thermal_lost_at_ns is None and c.next_period(3 * S).lining_temperature_C == 41.0
    assert c.waiting_for() == 'clutch_temperatures stamped 0.005 s'


def test_the_clock_is_repeated_only_while_clamp_load_is_awaited():
    c = lockstep(thermal_coupling=False)
    assert c.waiting_for_clamp_load_since(wall_ns=S) == S
    c.offer_clamp_load(0, 1.0, 'x')
    c.next_period(wall_ns=S)
    assert c.waiting_for_clamp_load_since(wall_ns=3 * S) == 2 * S


def test_settings_must_put_the_coupling_period_on_the_grid():
    assert CouplingSettings.from_seconds(P, 0.01).coupling_periods == 10
    with pytest.raises(ValueError, match='whole number'):
        CouplingSettings.from_seconds(P, 0.0015)
    with pytest.raises(ValueError, match='whole number'):
        LockstepCoupling(CouplingSettings(period_ns=P, coupling_periods=0), guard())


def realtime(periods=None, **settings):
    coupling = RealtimeCoupling(CouplingSettings(period_ns=P, **settings),
                                ClampLoadGuard(GuardSettings(max_clamp_load_N=12000.0,
                                                             accepted_source_id='ecu')),
                                max_catch_up_periods=2, periods=periods)
    coupling.start(wall_ns=10 * S)
    return coupling


def test_realtime_periods_are_due_at_their_end_and_catch_up_is_bounded_and_counted():
    c = realtime()
    assert c.deadline_ns() == 10 * S + P
    assert c.due_periods(10 * S + P // 2) == 0
    assert c.due_periods(10 * S + P) == 1
    c.next_period(10 * S + P)
    c.published(10 * S + P + 100)
    assert c.due_periods(10 * S + 8 * P) == 3, 'behind by 7: 1 + max_catch_up_periods'
    for _ in range(3):
        c.next_period(0)
        c.published(10 * S + 8 * P)
    assert c.timing.overruns == 1 and c.timing.max_lag_periods == 7
    assert c.timing.late_periods == 3, 'periods 1-3 were published more than a period late'
    assert c.lag_now_periods(10 * S + 8 * P) == 3


def test_a_realtime_catch_up_never_runs_past_the_runs_last_period():
    c = realtime(periods=4)
    assert c.due_periods(10 * S + 3 * P) == 3
    for _ in range(3):
        c.next_period(0)
    assert c.due_periods(10 * S + 9 * P) == 1, 'the 4th and last period only'
    c.next_period(0)
    assert c.due_periods(10 * S + 20 * P) == 0


def test_realtime_commands_are_judged_at_their_arrival_and_held_then_ramped_on_silence():
    c = realtime(thermal_coupling=False)
    assert c.offer_clamp_load(0, 3000.0, 'ecu', wall_ns=10 * S) == 'accepted'
    assert c.offer_clamp_load(0, 3000.0, 'other', wall_ns=10 * S) == 'wrong_source'
    assert c.offer_clamp_load(5 * S, 1.0, 'ecu', wall_ns=10 * S) == 'future'
    loads = [c.next_period(0).clamp_load_N for _ in range(300)]
    assert loads[0] == 3000.0 and loads[100] == 3000.0
    assert loads[-1] < 3000.0 and c.guard.ramping, 'silence > input_timeout_s ramps down'


def test_realtime_uses_the_newest_temperature_until_it_is_too_old():
    c = realtime(temperature_timeout_ns=S)
    assert c.next_period(10 * S).lining_temperature_C == 20.0
    c.offer_temperature(33.0, wall_ns=10 * S)
    assert c.next_period(10 * S + P).lining_temperature_C == 33.0
    assert c.offer_temperature(float('inf'), wall_ns=10 * S) == 'rejected'
    assert c.next_period(12 * S).lining_temperature_C == 20.0
    assert 'silent' in c.temperature_source
