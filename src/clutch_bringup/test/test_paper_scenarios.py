"""The paper's thermal scenarios on the coupled model (Figs. 7 and 8)."""
import numpy as np
import pytest

from clutch_bringup import paper_scenarios as ps
from clutch_driver_input.profiles import load_profile, shipped


@pytest.fixture(scope='module')
def singles():
    return {lining: ps.single_engagement(lining) for lining in ('new', 'worn')}


def test_new_lining_ends_a_single_engagement_hotter_than_the_worn_one(singles):
    new = ps.temperatures_at(singles['new'], ps.ENGAGEMENT_S)
    worn = ps.temperatures_at(singles['worn'], ps.ENGAGEMENT_S)
    assert new[0] > worn[0] > 20.0                      # lining (disc)
    for r in singles.values():                           # every body warmed, none cooled below 20
        assert np.all(r.thermal[:, :3] >= 20.0 - 1e-12)
        # the thermal network received exactly the dynamics' friction work
        assert r.thermal[-1, 3] == pytest.approx(r.samples()[-1].friction_work, rel=1e-12)


def test_calibrated_lining_share_reaches_the_papers_single_engagement_temperature():
    loads = ps.engagement_loads()
    share = ps.calibrate_lining_share('new', ps.PAPER_SINGLE_C['new'], loads)
    assert 0.0565 < share < 1.0                          # more than the effusivity rule gives
    r = ps.single_engagement('new', loads, heat_partition_to_lining=share)
    assert ps.temperatures_at(r, ps.ENGAGEMENT_S)[0] == pytest.approx(22.4, abs=1e-3)


def test_consecutive_engagements_heat_up_the_clutch_and_every_take_off_starts_from_rest_at_idle():
    """The Fig. 8 series as data (the shipped profile): the brake stops the vehicle and the
    idle governor returns the engine to idle between take-offs; the clutch gets hotter."""
    from clutch_dynamics import kernel
    r = ps.consecutive_series('new', cycles=3)
    n = len(r.simulator.names)
    cycle = int(round(ps.series_cycle_s(load_profile(shipped(ps.SERIES_PROFILE))) * 1000))
    engine = r.dynamics[:, kernel.R_SCALARS + n]
    vehicle = r.dynamics[:, kernel.R_VEHICLE_SPEED]
    for c in range(3):
        start = c * cycle
        assert abs(engine[start] - 100.0) < 2.0 and abs(vehicle[start]) < 0.01
        assert vehicle[start:start + cycle].max() > 2.0          # it drove off
    peaks = [r.thermal[c * cycle:(c + 1) * cycle, 0].max() for c in range(3)]
    assert peaks[0] < peaks[1] < peaks[2]                         # hotter after each engagement
    assert r.thermal[-1, 0] < peaks[-1]                           # cooling while it waits


@pytest.mark.parametrize('profile', ['hurried_takeoff', 'clamp_load_dip'])
def test_loss_of_clamp_load_gives_stick_slip_with_the_new_lining_only(profile):
    """The paper's cited judder cause (Section 1: hurried pedal release, loss of clamp
    load): the new lining locks, breaks loose and locks again; the worn one locks once."""
    from clutch_dynamics.engagement_metrics import stick_slip_transitions
    from clutch_bringup.coupled import profile_loads, simulate
    from clutch_driver_input.profiles import load_profile, shipped
    loads = profile_loads(load_profile(shipped(profile)), 1000)
    transitions = {}
    for lining in ('new', 'worn'):
        r = simulate(loads, lining=lining)
        transitions[lining] = stick_slip_transitions([int(s.mode) for s in r.samples()])
    assert transitions == {'new': 3, 'worn': 1}


def test_a_marginal_unlock_sticks_again_instead_of_driving_the_slip_it_opposes():
    """Release with the throttle closed and the brake on (the Fig. 8 cycle): the clamp load
    falls until the torque to stay locked exceeds the capacity by 0.1 N m, and within the
    next step that torque falls back under it. The slip that starts must return through
    zero and stick, never run the other way under a forward friction torque (which would
    make friction power negative and the friction work decrease)."""
    from clutch_bringup import coupled
    from clutch_dynamics import kernel
    from clutch_dynamics.friction import FrictionMode
    profile = load_profile(shipped('gkinis2019_fig8_consecutive'))
    periods = 1200
    result = coupled.simulate(coupled.profile_loads(profile, periods),
                              **coupled.profile_driver_inputs(profile, periods), lining='new',
                              thermal_overrides={'heat_partition_to_lining': 0.1576})
    power = result.dynamics[:, kernel.R_FRICTION_POWER]
    work = result.dynamics[:, kernel.R_W_FRICTION]
    assert power.min() >= 0.0 and np.diff(work).min() >= 0.0
    modes = result.dynamics[1070:1080, kernel.R_MODE]
    assert FrictionMode.LOCKED in modes[3:], 'the clutch sticks again after the marginal unlock'
