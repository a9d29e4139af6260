"""The engagement metrics of an offline coupled run (what a sweep row carries) are the
`inspect report` numbers of the bag of the same run, exactly."""
import numpy as np
import pytest

from clutch_bag import engagement
from clutch_dynamics import engagement_metrics
from clutch_bringup import coupled, coupled_metrics
from clutch_bringup import scenario as scn
from clutch_bringup.resimulate import write_bag


@pytest.mark.parametrize('lining, thermal_coupling', [('new', True), ('worn', False)])
def test_metrics_of_a_run_equal_inspect_report_of_its_bag(tmp_path, lining, thermal_coupling):
    s = scn.load_scenario('engagement_new', lining=lining, duration_s=0.45, thermal_coupling=thermal_coupling)
    result = coupled.simulate(scn.clamp_loads(s), **scn.simulate_arguments(s))
    write_bag(tmp_path / 'bag', result, [])
    from_bag = engagement_metrics.report(engagement.collect(tmp_path / 'bag', progress=False))
    assert coupled_metrics.report(result) == from_bag
    assert from_bag['stick_slip_transitions'] == 1 and from_bag['judder_index_rad_s2'] > 0
    assert (from_bag['peak_disc_temperature_C'] is None) == (not thermal_coupling)


def test_outputs_are_the_scalar_entries_of_the_report():
    s = scn.load_scenario('short_test', duration_s=0.05)
    report = coupled_metrics.report(coupled.simulate(scn.clamp_loads(s), **scn.simulate_arguments(s)))
    scalars = {name for name, value in report.items() if not isinstance(value, list) and name != 'duration_s'}
    assert scalars == set(coupled_metrics.OUTPUTS)


def test_stamp_seconds_is_the_bag_readers_sec_plus_nanosec():
    stamps = np.array([0, 1, 333_000_000, 1_000_000_001, 7_123_456_789])
    assert list(coupled_metrics.stamp_seconds(stamps)) == [s // 10 ** 9 + 1e-9 * (s % 10 ** 9) for s in stamps]
