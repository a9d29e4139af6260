"""Pure thermal network (clutch_thermal.network): energy balance, closed forms, partition, inputs;
and the thermal node's contact books (clutch_thermal.contact_books): sessions of the dynamics."""
import math

import numpy as np
import pytest

from clutch_thermal.contact_books import ADVANCE, DROPPED, HELD, ContactBooks
from clutch_thermal.network import ThermalNetwork, effusivity, lining_heat_share
from clutch_thermal.parameters import ThermalParameterError, load_parameters

# Table A4 / Table A2 of Gkinis et al. (2019), typed in again here on purpose
STEEL_RHO_C = 7200.0 * 360.0
FLYWHEEL_FACE_M2 = math.pi * (0.150 ** 2 - 0.013 ** 2)


def balance_residual(sample):
    return sample.heat_generated - (sample.heat_stored + sample.heat_convected + sample.heat_conducted_out)


def test_lining_density_follows_table_a2():
    assert load_parameters(lining='new').lining_density_kg_m3 == pytest.approx(0.652 / (8.3e-7 * 542))
    assert load_parameters(lining='worn').lining_density_kg_m3 == pytest.approx(1250.0, rel=1e-3)


def test_energy_balance_closes_to_round_off_at_every_step():
    rng = np.random.default_rng(7)
    network = ThermalNetwork.from_config(lining='worn', initial_temperature_C=35.0,
                                         engine_compartment_temperature_C=60.0)
    work, t = 0.0, 0.0
    for _ in range(5000):
        t += rng.choice([1e-4, 1e-3, 0.05, 3.0])
        work += rng.exponential(20.0) * (rng.random() < 0.7)
        sample = network.advance(t, work, rng.uniform(-400, 400), rng.uniform(0, 400))
        scale = max(abs(sample.heat_generated), abs(sample.heat_stored), abs(sample.heat_convected),
                    abs(sample.heat_conducted_out))
        assert abs(balance_residual(sample)) <= 1e-9 * scale
    assert sample.heat_generated == pytest.approx(work)


def test_no_heat_keeps_everything_at_ambient():
    network = ThermalNetwork.from_config()
    for k in range(1, 2001):
        sample = network.advance(k * 1e-3, 0.0, 100.0, 30.0)
    assert (sample.disc_temperature, sample.flywheel_temperature,
            sample.pressure_plate_temperature) == (20.0, 20.0, 20.0)
    assert sample.heat_generated == sample.heat_stored == sample.heat_convected == 0.0


def test_hot_clutch_cools_monotonically_towards_ambient():
    network = ThermalNetwork.from_config(initial_temperature_C=80.0)
    previous = network.sample()
    for k in range(1, 400):
        sample = network.advance(k * 60.0, 0.0, 100.0, 100.0)
        assert 20.0 < sample.flywheel_temperature < previous.flywheel_temperature
        previous = sample
    assert sample.disc_temperature == pytest.approx(20.0, abs=0.5)
    assert sample.heat_stored < 0.0 < sample.heat_convected


def test_constant_power_reaches_the_steady_state_of_an_independently_assembled_network():
    """Fixed h; steady state G T = q solved with numpy from the geometry typed in here."""
    h, power = 12.0, 300.0
    params = load_parameters(fixed_convection_W_m2K=h, contact_conductance_W_m2K=5000.0)
    network = ThermalNetwork(params)
    lining_area = math.pi * (0.145 ** 2 - 0.1 ** 2)
    g_f = lining_area / (0.005 / 0.652 + 1 / 5000.0 + 0.025 / 55.0)
    g_p = lining_area / (0.005 / 0.652 + 1 / 5000.0 + 0.0275 / 55.0)
    h_d = h * 2 * math.pi * (0.1 + 0.145) * 0.01
    h_f = h * (2 * FLYWHEEL_FACE_M2 - math.pi * (0.145 ** 2 - 0.1 ** 2) + 2 * math.pi * 0.15 * 0.05) + 2.75
    h_p = h * (math.pi * (0.145 ** 2 - 0.1 ** 2) + 2 * math.pi * (0.1 + 0.145) * 0.055) + 0.5
    share = lining_heat_share(params)
    conductance = np.array([[g_f + g_p + h_d, -g_f, -g_p], [-g_f, g_f + h_f, 0.0], [-g_p, 0.0, g_p + h_p]])
    rise = np.linalg.solve(conductance, power * np.array([share, (1 - share) / 2, (1 - share) / 2]))
    for k in range(1, 200):
        sample = network.advance(k * 1e4, power * k * 1e4, 50.0, 50.0)
    got = np.array([sample.disc_temperature, sample.flywheel_temperature,
                    sample.pressure_plate_temperature]) - 20.0
    np.testing.assert_allclose(got, rise, rtol=1e-9)


def test_isolated_flywheel_cools_exponentially_with_its_time_constant():
    h = 10.0
    network = ThermalNetwork.from_config(initial_temperature_C=70.0, fixed_convection_W_m2K=h,
                                         contact_conductance_W_m2K=1e-12)
    capacity = STEEL_RHO_C * 0.05 * FLYWHEEL_FACE_M2
    exposed = (FLYWHEEL_FACE_M2 + math.pi * (0.1 ** 2 - 0.013 ** 2) + math.pi * (0.150 ** 2 - 0.145 ** 2)
               + 2 * math.pi * 0.15 * 0.05)
    tau = capacity / (h * exposed + 2.75)
    for k in range(1, 100_001):
        sample = network.advance(k * 1e-3, 0.0, 0.0, 0.0)
    expected = 20.0 + 50.0 * math.exp(-100.0 / tau)
    assert sample.flywheel_temperature == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize('lining', ['new', 'worn'])
def test_interface_heat_is_split_by_thermal_effusivity(lining):
    params = load_parameters(lining=lining)
    steel = effusivity(55.0, 7200.0, 360.0)
    own = effusivity(params.lining_conductivity_W_mK, params.lining_density_kg_m3,
                     params.lining_specific_heat_J_kgK)
    network = ThermalNetwork(params)
    sample = network.advance(1e-7, 10.0, 0.0, 0.0)   # too short for conduction to matter
    lining_heat = network.capacity_disc_J_K * (sample.disc_temperature - 20.0)
    assert lining_heat / 10.0 == pytest.approx(own / (own + steel), rel=1e-4)
    flywheel_heat = network.capacity_flywheel_J_K * (sample.flywheel_temperature - 20.0)
    pp_heat = network.capacity_pressure_plate_J_K * (sample.pressure_plate_temperature - 20.0)
    assert flywheel_heat == pytest.approx(pp_heat, rel=1e-4)


def test_configured_partition_replaces_the_effusivity_rule():
    network = ThermalNetwork.from_config(heat_partition_to_lining=0.5)
    sample = network.advance(1e-7, 10.0, 0.0, 0.0)
    assert network.capacity_disc_J_K * (sample.disc_temperature - 20.0) == pytest.approx(5.0, rel=1e-4)


def test_new_lining_runs_hotter_than_worn_for_the_same_heat():
    """Same take-off heat (8 kJ, linear slip decay over 0.5 s): the new lining's larger
    effusivity takes a larger share; the steel parts see almost the same heat."""
    finals = {}
    for lining in ('new', 'worn'):
        network = ThermalNetwork.from_config(lining=lining)
        work = 0.0
        for k in range(1, 501):
            work += 2 * 8000.0 / 0.5 * (1 - k / 500) * 1e-3
            sample = network.advance(k * 1e-3, work, 100.0, 100.0 * k / 500)
        finals[lining] = sample
    assert finals['new'].disc_temperature > finals['worn'].disc_temperature + 0.2
    assert finals['new'].flywheel_temperature == pytest.approx(finals['worn'].flywheel_temperature, abs=0.05)


@pytest.mark.parametrize('t_end, work, omega_f, omega_d', [
    (0.0, 1.0, 0.0, 0.0),             # not after t
    (float('nan'), 1.0, 0.0, 0.0),
    (0.001, float('nan'), 0.0, 0.0),
    (0.001, float('inf'), 0.0, 0.0),
    (0.001, 1.0, float('nan'), 0.0),
    (0.001, 1.0, 0.0, float('inf')),
])
def test_bad_inputs_are_rejected_and_leave_the_network_unchanged(t_end, work, omega_f, omega_d):
    network = ThermalNetwork.from_config()
    with pytest.raises(ValueError):
        network.advance(t_end, work, omega_f, omega_d)
    assert network.t == 0.0 and network.sample().disc_temperature == 20.0
    assert network.advance(0.001, 1.0, 0.0, 0.0).heat_generated == 1.0


def test_decreasing_friction_work_is_rejected_with_a_clear_message():
    network = ThermalNetwork.from_config()
    network.advance(0.001, 5.0, 0.0, 0.0)
    with pytest.raises(ValueError, match='non-decreasing'):
        network.advance(0.002, 4.0, 0.0, 0.0)


def test_restart_moves_the_time_origin_and_work_reference():
    network = ThermalNetwork.from_config()
    network.restart(3.0, 100.0)
    sample = network.advance(3.001, 101.0, 0.0, 0.0)
    assert sample.t == 3.001 and sample.heat_generated == pytest.approx(1.0)


@pytest.mark.parametrize('kwargs, match', [
    ({'lining': 'old'}, 'unknown lining'),
    ({'no_such_parameter': 1.0}, 'unknown thermal parameter'),
    ({'friction_surfaces': 3}, 'friction_surfaces must be 2'),
    ({'contact_conductance_W_m2K': 0.0}, 'must be > 0'),
    ({'heat_partition_to_lining': 1.5}, r'\[0, 1\]'),
    ({'ambient_temperature_C': float('nan')}, 'finite'),
])
def test_bad_parameters_are_rejected_with_the_reason(kwargs, match):
    with pytest.raises(ThermalParameterError, match=match):
        load_parameters(**kwargs)


def test_missing_parameter_file_names_the_file(tmp_path):
    with pytest.raises(ThermalParameterError, match='cannot read'):
        load_parameters(tmp_path / 'absent.yaml')


#: a network stepped through laminar and turbulent faces, rests, long gaps and a fixed
#: coefficient; prints the samples' float64 bytes (hex), run here and under NUMBA_DISABLE_JIT
STEP_SERIES = '''
import numpy as np
from clutch_thermal.network import ThermalNetwork
rng = np.random.default_rng(3)
rows = []
for lining, overrides in (('new', {}), ('state:0.3', {}), ('worn', {'fixed_convection_W_m2K': 12.0})):
    network, t, work = ThermalNetwork.from_config(lining=lining, **overrides), 0.0, 0.0
    for _ in range(3000):
        t += float(rng.choice([1e-3, 1e-2, 0.37]))
        work += float(rng.exponential(5.0)) * float(rng.random() < 0.7)
        flywheel = float(rng.choice([0.0, -0.0, rng.normal(100, 50), rng.uniform(0, 3000)]))
        disc = float(rng.choice([0.0, rng.normal(50, 50), -rng.uniform(0, 3000)]))
        rows.append(network.advance(t, work, flywheel, disc)[:8])
print(np.array(rows).tobytes().hex())
'''


@pytest.mark.slow
def test_the_compiled_step_is_the_same_arithmetic_as_its_source_run_by_cpython():
    """network_step.advance compiled (numba) against the same source run by CPython
    (NUMBA_DISABLE_JIT): every sample to the last bit, the convection's pow and sqrt over
    laminar and turbulent Reynolds numbers included."""
    import os
    import subprocess
    import sys
    runs = [subprocess.run([sys.executable, '-c', STEP_SERIES], capture_output=True, text=True,
                           env={**os.environ, 'NUMBA_DISABLE_JIT': jit}, check=True).stdout
            for jit in ('0', '1')]
    assert len(runs[0]) > 1000 and runs[0] == runs[1]


# ---- the thermal node's contact books (clutch_thermal.contact_books): sessions of the dynamics
PERIOD_NS = 1_000_000


def book(books, stamps_and_work, power=100.0):
    """Offer (stamp [periods], friction work [J]) contacts; their Bookings."""
    return [books.offer(k * PERIOD_NS, work, power, 100.0, 40.0) for k, work in stamps_and_work]


def test_a_restarted_realtime_dynamics_session_is_followed_with_the_heat_kept():
    """Realtime: the new session's stamps go on (the system clock), its friction work starts
    again from 0. The contact that breaks the session is answered with no heat, the next
    one confirms the new session, and from then on the network's work is the old session's
    plus the new one's: nothing lost, nothing twice."""
    books = ContactBooks(PERIOD_NS)
    old = book(books, [(0, 0.0), (1, 10.0), (2, 2821.6)])
    # the dynamics restarts: 3 s later on the wall clock, friction work from 0
    new = book(books, [(3000, 0.0), (3001, 0.5), (3002, 1.5)])
    assert [b.answer for b in old + new] == [HELD] + [ADVANCE] * 5
    assert [b.work_J for b in new] == [2821.6, 2821.6 + 0.5, 2821.6 + 1.5]
    assert [b.time_s for b in new] == [3.0, 3.001, 3.002]      # the clock went on: the clutch cooled
    assert not any(b.rejected for b in new)
    assert new[1].new_session and 'friction_work decreased from 2821.6 J to 0.0 J' in new[1].new_session
    assert books.sessions == 2 and books.offset_J == 2821.6


def test_a_restarted_lockstep_dynamics_session_is_followed_and_network_time_goes_on():
    """Lockstep: simulated time restarts at 0 too. The t = 0 contact is answered with the
    temperatures held (the restarted dynamics waits for that answer), and network time goes
    on from where it was."""
    books = ContactBooks(PERIOD_NS)
    book(books, [(0, 0.0), (1, 1.0), (2500, 300.0)])
    new = book(books, [(0, 0.0), (1, 0.25), (2, 0.5)])
    assert [b.answer for b in new] == [HELD, ADVANCE, ADVANCE]
    assert [b.time_s for b in new[1:]] == [2.501, 2.502]
    assert [b.work_J for b in new[1:]] == [300.25, 300.5]
    assert [b.missed for b in new] == [0, 0, 0]
    assert 'network time goes on' in new[1].new_session


def test_a_stray_contact_is_rejected_and_the_session_goes_on():
    """One contact that breaks the session, followed by the session itself: it was a stray,
    rejected when the next contact shows it; its work is never booked."""
    books = ContactBooks(PERIOD_NS)
    bookings = book(books, [(0, 0.0), (1, 5.0), (2, 0.0), (3, 6.0), (1, 6.0), (4, 7.0), (4, 9.0)])
    assert [b.answer for b in bookings] == [HELD, ADVANCE, ADVANCE, ADVANCE, HELD, ADVANCE, DROPPED]
    assert [b.work_J for b in bookings if b.answer == ADVANCE] == [5.0, 5.0, 6.0, 7.0]
    rejected = [problem for b in bookings for _, problem in b.rejected]
    assert rejected == ['friction_work decreased from 5.0 J to 0.0 J, and the next contact continued '
                        'the session before it',
                        'stamp 0.001 s is before the last contact 0.003 s, and the next contact '
                        'continued the session before it',
                        'the same stamp as the last contact; dropped']
    assert books.sessions == 1 and books.offset_J == 0.0


def test_advance_calls_the_compiled_step_without_its_dispatcher_with_the_same_bits():
    from clutch_thermal import network_step
    network = ThermalNetwork.from_config(lining='new')
    state = network.state.copy()
    network.advance(1e-3, 5.0, 200.0, 150.0)
    assert network._advance is not None, 'the compiled entry point is kept'
    assert network_step.advance(state, network.coefficients, 1e-3, 5.0, 200.0, 150.0) == network_step.OK
    assert network.state.tobytes() == state.tobytes()
