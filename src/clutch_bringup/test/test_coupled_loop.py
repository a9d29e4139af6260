"""The compiled coupled loop (clutch_bringup.coupled_loop, coupled.simulate's default) equals
the Python path (a round per period through the period protocol, the simulator and
ThermalNetwork.advance: the node's own objects) to the last bit: every record row, every
thermal row, the loads in force and the models' state afterwards, or the same error."""
import math

import numpy as np
import pytest

from clutch_bringup import coupled
from clutch_bringup.paper_scenarios import PAPER_COUPLING_PERIODS, engagement_loads
from clutch_driver_input.profiles import load_profile, shipped
from clutch_dynamics.friction import FrictionMode
from clutch_dynamics.period_protocol import Divergence
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_dynamics.stability import StepStabilityWarning


def both(loads, **arguments):
    """(Python path result, compiled result) of the same run."""
    return tuple(coupled.simulate(loads, compiled=compiled, **arguments) for compiled in (False, True))


def assert_bit_identical(python, compiled):
    for name in ('stamp_ns', 'dynamics', 'thermal', 'clamp_load_N'):
        a, b = getattr(python, name), getattr(compiled, name)
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), name
    sim_a, sim_b = python.simulator, compiled.simulator
    assert (sim_a.t, sim_a.clamp_load, sim_a.lining_temperature) == \
        (sim_b.t, sim_b.clamp_load, sim_b.lining_temperature)
    assert sim_a.record().tobytes() == sim_b.record().tobytes()
    assert sim_a.state.tobytes() == sim_b.state.tobytes()
    if python.network is not None:
        assert python.network.state.tobytes() == compiled.network.state.tobytes()


def stick_slip_transitions(result):
    modes = result.dynamics[:, 1].astype(int)
    locked = modes == FrictionMode.LOCKED
    return int(np.count_nonzero(locked[1:] != locked[:-1]))


@pytest.mark.parametrize('lining, coupling_periods', [('new', 10), ('new', 1), ('worn', 10),
                                                      ('state:0.3', 7)])
def test_the_paper_engagement(lining, coupling_periods):
    python, compiled = both(engagement_loads(), lining=lining, coupling_periods=coupling_periods)
    assert_bit_identical(python, compiled)
    assert stick_slip_transitions(compiled) == 1


def test_a_clamp_load_dip_with_stick_slip_and_the_generic_kernel():
    loads = coupled.profile_loads(load_profile(shipped('clamp_load_dip')), 900)
    python, compiled = both(loads, lining='new', coupling_periods=10)
    assert_bit_identical(python, compiled)
    assert stick_slip_transitions(compiled) >= 3
    runs = [coupled.simulate(loads[:300], compiled=compiled, coupling_periods=10,
                             simulator=DrivelineSimulator.from_config(generated_step=False))
            for compiled in (False, True)]
    assert_bit_identical(*runs)


@pytest.mark.parametrize('coupling_periods', [10, PAPER_COUPLING_PERIODS])   # the node's, paper_scenarios'
def test_the_fig8_series_with_engine_demand_and_brake_and_a_continued_run(coupling_periods):
    profile = load_profile(shipped('gkinis2019_fig8_consecutive'))
    periods = 8000                                   # two cycles of 4 s
    loads = coupled.profile_loads(profile, periods + 1200)
    driver = coupled.profile_driver_inputs(profile, periods + 1200)
    first = {name: values[:periods] for name, values in driver.items()}
    python, compiled = both(loads[:periods], coupling_periods=coupling_periods, **first)
    assert_bit_identical(python, compiled)
    assert np.nanmin(compiled.dynamics[:, 4]) < 0.0        # the closed throttle: a negative engine torque
    assert np.any(first['brake_torques_Nm'] > 0.0)
    # the next cycle continues the same models (first period != 0, blocks counted from there)
    rest = {name: values[periods:] for name, values in driver.items()}
    again = [coupled.simulate(loads[periods:], simulator=run.simulator, network=run.network,
                              coupling_periods=coupling_periods, compiled=compiled, **rest)
             for run, compiled in ((python, False), (compiled, True))]
    assert again[0].stamp_ns[0] == 8_000_000_000
    assert_bit_identical(*again)


def test_without_thermal_coupling():
    python, compiled = both(engagement_loads()[:400], lining='worn', thermal_coupling=False,
                            lining_temperature_C=55.0, coupling_periods=10)
    assert_bit_identical(python, compiled)
    assert np.all(compiled.dynamics[1:, 3] == 55.0) and np.all(np.isnan(compiled.thermal))


def test_hostile_commands_get_the_input_guards_decisions():
    """NaN, infinite and negative values are rejected (the command before holds), loads and
    brakes above their maxima clamped, a NaN demand is 'not commanded': the guard's own
    decisions, on both paths."""
    loads = engagement_loads()[:200].copy()
    demands = np.full(200, math.nan)
    brakes = np.zeros(200)
    loads[[20, 21, 60]] = [math.nan, -5.0, math.inf]
    loads[100:110] = 20000.0                     # above max_clamp_load_N (12 kN)
    demands[30:40], demands[50] = 120.0, math.inf
    brakes[70], brakes[80:90] = math.nan, 9000.0     # above max_brake_torque_Nm (8 kN m)
    python, compiled = both(loads, engine_torque_demands_Nm=demands, brake_torques_Nm=brakes,
                            coupling_periods=10)
    assert_bit_identical(python, compiled)
    held = compiled.clamp_load_N[1:]
    assert held[20] == held[21] == held[19] == loads[19] and held[60] == loads[59]
    assert np.all(held[100:110] == 12000.0) and held[50] == loads[49]
    assert np.all(np.isfinite(compiled.dynamics))


@pytest.mark.filterwarnings(f'ignore::{StepStabilityWarning.__module__}.{StepStabilityWarning.__name__}')
def test_a_divergence_is_the_same_error():
    loads = engagement_loads()[:300]
    errors = []
    for compiled in (False, True):
        with pytest.raises(Divergence) as raised:
            coupled.simulate(loads, dynamics_overrides={'integration_method': 'rk4', 'step_s': 1e-3},
                             coupling_periods=10, compiled=compiled)
        errors.append(str(raised.value))
    assert errors[0] == errors[1] and 'non-finite' in errors[0]


def test_the_commands_taken_as_they_are_get_the_guards_decisions():
    """commands_in_force's numpy path (finite, non-negative commands) against the guard
    judging them one by one."""
    rng = np.random.default_rng(5)
    stamps = np.arange(500, dtype=np.int64) * 1_000_000
    loads = rng.choice([0.0, -0.0, 11999.0, 12000.0, 12001.0, 5e5], 500)
    demands = rng.choice([math.nan, -50.0, 0.0, 300.0], 500)
    brakes = rng.choice([0.0, 7999.0, 8000.0, 1e6], 500)
    params = DrivelineSimulator.from_config().params
    fast = coupled.commands_in_force(coupled.offline_guard(params), stamps, loads, demands, brakes, 250.0)
    one_by_one = coupled.commands_in_force(coupled.offline_guard(params), np.append(stamps, 500_000_000),
                                           np.append(loads, math.nan), np.append(demands, 0.0),
                                           np.append(brakes, 0.0), 250.0)
    for a, b in zip(fast, one_by_one):
        assert a.tobytes() == b[:-1].tobytes()
