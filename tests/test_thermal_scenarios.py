"""Synthetic-history scenarios of the paper's Figs. 7 and 8 (thermal network alone)."""
import pytest

from clutch_thermal.network import ThermalNetwork
from clutch_thermal.scenarios import calibrate_lining_share, run_cycle, single_engagement


def test_a_cycle_delivers_exactly_its_heat_and_closes_the_balance():
    network = ThermalNetwork.from_config()
    engaged, end = run_cycle(network, 3000.0, cycle_s=2.0)
    assert engaged.t == pytest.approx(0.5) and end.t == pytest.approx(2.0)
    assert end.heat_generated == pytest.approx(3000.0, rel=1e-12)
    assert end.heat_generated == pytest.approx(end.heat_stored + end.heat_convected + end.heat_conducted_out,
                                               rel=1e-12)


def test_single_engagement_new_lining_ends_hotter_than_worn_with_the_same_heat():
    assert single_engagement('new', 3000.0).disc_temperature > single_engagement('worn', 3000.0).disc_temperature


def test_calibrated_share_reproduces_its_target():
    share = calibrate_lining_share('new', 22.4)
    assert 0.0 < share < 1.0
    assert single_engagement('new', heat_partition_to_lining=share).disc_temperature == pytest.approx(22.4, abs=1e-6)
    assert calibrate_lining_share('new', 500.0) is None
