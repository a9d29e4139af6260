"""The paper's thermal scenarios on the coupled model (Figs. 7 and 8)."""
import numpy as np
import pytest

from clutch_bringup import paper_scenarios as ps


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


def test_consecutive_engagements_heat_up_the_clutch_step_by_step():
    ends, final = ps.consecutive_series('new', cycles=3)
    assert np.all(np.diff(ends[:, 0]) > 0.0)             # lining hotter after each engagement
    assert final[0] < ends[-1, 0]                        # and cooling during the last dwell


@pytest.mark.parametrize('profile', ['hurried_takeoff', 'clamp_load_dip'])
def test_loss_of_clamp_load_gives_stick_slip_with_the_new_lining_only(profile):
    """The paper's cited judder cause (Section 1: hurried pedal release, loss of clamp
    load): the new lining locks, breaks loose and locks again; the worn one locks once."""
    from clutch_bag.engagement import stick_slip_transitions
    from clutch_bringup.coupled import profile_loads, simulate
    from clutch_driver_input.profiles import load_profile, shipped
    loads = profile_loads(load_profile(shipped(profile)), 1000)
    transitions = {}
    for lining in ('new', 'worn'):
        r = simulate(loads, lining=lining)
        transitions[lining] = stick_slip_transitions([int(s.mode) for s in r.samples()])
    assert transitions == {'new': 3, 'worn': 1}
