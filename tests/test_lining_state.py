"""A lining's life as a parameter: lining state s in [0, 1] between Table 1 / Table A2's new
(0) and worn (1) lining, in the pure models, the scenarios and the nodes' `lining` parameter."""
import dataclasses
import struct
import subprocess

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from clutch_bringup import coupled
from clutch_bringup import scenario as scn
from clutch_dynamics.friction import LiningError, load_lining, state_lining, table1_lining
from clutch_thermal.network import ThermalNetwork
from clutch_thermal.parameters import ThermalParameterError, ThermalParameters, load_parameters

from harness import executable
from test_thermal_node import FIELDS, PERIOD_NS, ContactBench, stamp_ns


def float_bits(value):
    return struct.pack('<d', value)


def thermal_bits(params):
    """Every field of a ThermalParameters, numbers as the 8 bytes of the float64 the network
    computes with (the file's 542 and the interpolated 542.0 are one value)."""
    values = {f.name: getattr(params, f.name) for f in dataclasses.fields(ThermalParameters)}
    return {name: float_bits(float(v)) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
            for name, v in values.items()}


@pytest.mark.parametrize('state, name', [(0.0, 'new'), (1.0, 'worn'), (0, 'new'), (1, 'worn')])
def test_friction_table_at_the_two_ends_is_the_new_and_the_worn_lining_bit_for_bit(state, name):
    interpolated, table = state_lining(state), table1_lining(name)
    assert interpolated.name == name
    for field in ('temperatures', 'speeds', 'mu'):
        got, want = getattr(interpolated, field), getattr(table, field)
        assert got.dtype == want.dtype and got.shape == want.shape
        assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize('state, name', [(0.0, 'new'), (1.0, 'worn'), ('state:0', 'new'), ('state:1.0', 'worn')])
def test_thermal_properties_at_the_two_ends_are_the_new_and_the_worn_lining_bit_for_bit(state, name):
    assert thermal_bits(load_parameters(lining=state)) == thermal_bits(load_parameters(lining=name))


def test_between_the_ends_every_value_is_the_linear_interpolation():
    new, worn = table1_lining('new'), table1_lining('worn')
    for s in (0.25, 0.5, 0.8):
        mu = state_lining(s).mu
        np.testing.assert_allclose(mu, (1 - s) * new.mu + s * worn.mu, rtol=1e-15, atol=1e-15)
        assert np.all((mu - np.minimum(new.mu, worn.mu) >= -1e-15) & (np.maximum(new.mu, worn.mu) - mu >= -1e-15))
    p_new, p_worn, p_half = (load_parameters(lining=x) for x in ('new', 'worn', 0.5))
    for field in ('lining_conductivity_W_mK', 'lining_specific_heat_J_kgK', 'lining_diffusivity_m2_s'):
        assert getattr(p_half, field) == pytest.approx(0.5 * (getattr(p_new, field) + getattr(p_worn, field)),
                                                       rel=1e-15)
    # the density follows from k / (alpha c) as at the ends: between them, not their mean
    assert p_worn.lining_density_kg_m3 < p_half.lining_density_kg_m3 < p_new.lining_density_kg_m3


def test_one_state_has_one_canonical_name_in_every_spelling():
    for spelling in (0.3, 'state:0.3', 'state:0.30', 'state:3e-1', np.float64(0.3)):
        assert load_lining(spelling).name == 'state:0.3'
        assert load_parameters(lining=spelling).lining == 'state:0.3'
    assert load_lining('state:0.123456789').name == 'state:0.123456789'   # exact, not rounded


@pytest.mark.parametrize('bad', [1.5, -0.1, 'state:1.01', 'state:nan', 'state:inf', 'state:', 'state:x'])
def test_a_state_outside_zero_to_one_or_not_a_number_is_one_clear_error(bad):
    with pytest.raises(LiningError, match=r'lining .*(\[0, 1\]|not a number)'):
        load_lining(bad)
    with pytest.raises(ThermalParameterError, match=r'gkinis2019_thermal.yaml: lining'):
        load_parameters(lining=bad)


def test_scenario_takes_a_state_and_gives_both_nodes_its_canonical_name(tmp_path):
    path = tmp_path / 'mid_life.yaml'
    path.write_text('scenario:\n  lining: 0.30\n  duration_s: 0.2\n')
    s = scn.load_scenario(path)
    assert s.lining == 'state:0.3'
    assert scn.dynamics_parameters(s)['lining'] == scn.thermal_parameters(s)['lining'] == 'state:0.3'
    assert scn.simulate_arguments(s)['lining'] == 'state:0.3'
    assert scn.load_scenario(path, lining='state:0').lining == 'new'       # the end is the table
    path.write_text('scenario:\n  lining: 1.2\n')
    with pytest.raises(scn.ScenarioError, match=r'mid_life.yaml: lining: lining state must be in \[0, 1\]'):
        scn.load_scenario(path)
    path.write_text('scenario:\n  lining: half-worn\n')
    with pytest.raises(scn.ScenarioError, match=r'lining: must be new, worn, a lining state'):
        scn.load_scenario(path)


def test_coupled_run_at_state_zero_and_one_equals_the_new_and_the_worn_run():
    loads = np.linspace(400.0, 8000.0, 150)
    for state, name in ((0.0, 'new'), (1.0, 'worn')):
        a, b = coupled.simulate(loads, lining=state), coupled.simulate(loads, lining=name)
        assert a.dynamics.tobytes() == b.dynamics.tobytes()
        assert a.thermal.tobytes() == b.thermal.tobytes()
    middle = coupled.simulate(loads, lining=0.5)
    assert middle.network.lining == middle.simulator.lining.name == 'state:0.5'


# -- the nodes' `lining` parameter ---------------------------------------------------------
@pytest.fixture
def bench():
    bench = ContactBench()
    yield bench
    bench.close()


@pytest.mark.ros
def test_thermal_node_takes_a_state_and_matches_the_contacts_canonical_name(processes, bench):
    node = processes.start('clutch_thermal', 'thermal_node', '--ros-args', '-p', 'lining:=state:0.30')
    bench.connect()
    network = ThermalNetwork.from_config(lining=0.3)
    expected, work = [network.sample()], 0.0
    bench.publish(0, 0.0, 0.0, disc=0.0, lining='state:0.3')          # what dynamics_node publishes
    for k in range(1, 51):
        work += 8.0
        bench.publish(k * PERIOD_NS, work, 8000.0, 100.0, 0.5 * k, lining='state:0.3')
        expected.append(network.advance(k * PERIOD_NS / 1e9, work, 100.0, 0.5 * k))
    assert bench.spin_until(lambda: len(bench.temperatures) >= 51 and bench.diagnostics, 20.0), \
        processes.output(node)
    assert [stamp_ns(m) for m in bench.temperatures] == [k * PERIOD_NS for k in range(51)]
    for got, want in zip(bench.temperatures, expected):
        assert [getattr(got, f) for f in FIELDS] == [getattr(want, f) for f in FIELDS]
        assert got.lining == 'state:0.3'
    assert not any(s.level == DiagnosticStatus.ERROR for s in bench.diagnostics)
    bench.publish(51 * PERIOD_NS, work, 0.0, lining='new')               # another lining: reported
    assert bench.spin_until(lambda: any(s.level == DiagnosticStatus.ERROR and "'state:0.3'" in s.message
                                        for s in bench.diagnostics), 5.0)
    assert processes.interrupt(node) == 0


@pytest.mark.ros
@pytest.mark.parametrize('package, name', [('clutch_dynamics', 'dynamics_node'),
                                           ('clutch_thermal', 'thermal_node')])
def test_a_node_given_a_bad_lining_state_exits_2_with_one_line(package, name):
    result = subprocess.run([str(executable(package, name)), '--ros-args', '-p', 'lining:=state:1.5'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert 'Traceback' not in result.stderr
    errors = [line for line in result.stderr.splitlines() if 'error' in line]
    assert len(errors) == 1 and 'lining state must be in [0, 1]' in errors[0]
