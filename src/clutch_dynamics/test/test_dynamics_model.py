"""Physics of the driveline model: matrices, modes, friction, stick-slip, energy, accuracy."""
import math

import numpy as np
import pytest

from clutch_dynamics.engagement_metrics import judder_index, lockup_times, stick_slip_transitions
from clutch_dynamics import kernel, stability
from clutch_dynamics.methods import tableau
from clutch_dynamics.friction import FrictionMode, LiningError, csv_lining, load_lining
from clutch_dynamics.modes import elastic_frequencies_hz, locked_modes, slipping_modes
from clutch_dynamics.parameters import ParameterError, data_path, load_parameters
from clutch_dynamics.reference import ReferenceSolver
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_dynamics.topology import (TopologyError, assemble, assemble_locked,
                                      load_topology, parse_topology)

PERIOD = 1e-3
TABLE_A1_LOADS = np.array([400, 900, 2250, 3750, 5000, 7000, 10000.0])   # [N]


def table_a1_clamp_load(t):
    """Table A1's clamp loads spread evenly over 0.5 s, then held (Fig. 2 reconstruction)."""
    return float(np.interp(t, np.linspace(0.0, 0.5, 7), TABLE_A1_LOADS))


def run(sim, duration, clamp=table_a1_clamp_load, temperature=20.0):
    """Coupled-step loop of docs/architecture.md with a fixed temperature; samples per period."""
    samples = []
    for k in range(int(round(duration / PERIOD))):
        samples.append(sim.advance((k + 1) * PERIOD, clamp(k * PERIOD), temperature))
    return samples


@pytest.fixture(scope='module')
def paper():
    return load_topology(data_path('gkinis2019_powertrain.yaml'))


@pytest.fixture(scope='module')
def engagements():
    """2 s of the default scenario with both linings (0.5 s engagement, then locked drive)."""
    out = {}
    for lining in ('new', 'worn'):
        sim = DrivelineSimulator.from_config(lining=lining)
        out[lining] = (sim, run(sim, 2.0))
    return out


# -- matrices and modes -------------------------------------------------------------

def test_matrices_are_symmetric_and_match_the_corrected_appendix(paper):
    m = assemble(paper)
    assert m.names == ['engine', 'flywheel', 'clutch_disc', 'gearbox', 'differential',
                       'left_half_shaft', 'left_wheel', 'right_half_shaft', 'right_wheel']
    for a in (m.mass, m.stiffness, m.damping):
        np.testing.assert_array_equal(a, a.T)
    n1, n2, k2, k3 = 3.5, 4.25, 15000.0, 20000.0
    # A3 rows 3-4 (0-based 2-3) with the sign of row 4, column 3 corrected
    assert m.stiffness[2, 3] == m.stiffness[3, 2] == -n1 * k2
    assert m.stiffness[3, 3] == pytest.approx(n1 ** 2 * k2 + k3)
    assert m.stiffness[3, 4] == -n2 * k3
    assert m.mass[3, 3] == pytest.approx(0.0015 * n1 ** 2 + 0.0028)     # I4 n1^2 + I5
    locked = assemble_locked(paper)
    assert locked.stiffness.shape == (8, 8)
    assert locked.stiffness[1, 1] == pytest.approx(20000.0 + k2)        # A6: k1 + k2
    assert locked.mass[1, 1] == pytest.approx(0.3 + 0.045)              # I_2/3
    assert locked.stiffness[1, 2] == locked.stiffness[2, 1] == -n1 * k2


def test_natural_frequencies_of_both_configurations(paper):
    slipping = elastic_frequencies_hz(slipping_modes(paper))
    locked = elastic_frequencies_hz(locked_modes(paper))
    np.testing.assert_allclose(slipping, [4.13, 12.89, 46.9, 85.4, 115.5, 457.6, 563.1], atol=0.06)
    np.testing.assert_allclose(locked, [4.11, 4.37, 44.4, 83.8, 115.5, 452.1, 561.3], atol=0.06)
    assert slipping_modes(paper).frequencies_hz.size - slipping.size == 2   # two rigid modes


def test_printed_damping_is_stiffness_proportional_except_c2(paper):
    beta = [s.damping / s.stiffness for s in paper.shafts]
    assert [round(b, 6) for b in beta] == [0.0025, 0.001733, 0.0025, 0.0025, 0.0025, 0.0025, 0.0025]


def test_proportional_damping_option_gives_c_equal_beta_k():
    sim = DrivelineSimulator.from_config(damping_model='proportional', damping_ratio=0.03,
                                         damping_mode=1)
    k, c = sim.model.shaft_par[:, 2], sim.model.shaft_par[:, 3]
    beta = 2 * 0.03 / (2 * np.pi * 4.13)
    np.testing.assert_allclose(c / k, beta, rtol=2e-3)


# -- topology validation ------------------------------------------------------------

def rig(**changes):
    data = {'inertias': {'flywheel': 0.3, 'clutch_disc': 0.045}, 'shafts': [], 'gears': [],
            'clutch': {'driving': 'flywheel', 'driven': 'clutch_disc'},
            'engine_torque_on': 'flywheel', 'road_load_on': []}
    data.update(changes)
    return data


@pytest.mark.parametrize('changes, message', [
    ({'inertias': {'flywheel': 0.3, 'clutch_disc': 0.0}}, "inertia 'clutch_disc' must be > 0"),
    ({'clutch': {'driving': 'flywheel', 'driven': 'gearbox'}}, "missing inertia 'gearbox'"),
    ({'inertias': {'flywheel': 0.3, 'clutch_disc': 0.045, 'wheel': 1.0}}, 'not connected: wheel'),
    ({'inertias': {'flywheel': 'heavy', 'clutch_disc': 0.045}}, 'must be a number'),
    ({'shafts': [{'between': ['flywheel', 'flywheel'], 'stiffness [N m/rad]': 1,
                  'damping [N m s/rad]': 0}]}, 'connects'),
])
def test_invalid_topologies_get_a_clear_error(changes, message):
    with pytest.raises(TopologyError, match=message):
        parse_topology(rig(**changes))


def test_other_layouts_assemble():
    four = load_topology(data_path('gkinis2017_4dof.yaml'))
    assert four.coordinates == ['flywheel', 'clutch_disc', 'gearbox', 'vehicle']
    assert len(elastic_frequencies_hz(slipping_modes(four))) == 2


def test_parameter_file_units_are_checked(tmp_path):
    text = data_path('gkinis2019_parameters.yaml').read_text()
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text.replace('inner_radius [m]', 'inner_radius [mm]'))
    with pytest.raises(ParameterError, match='wrong unit'):
        load_parameters(bad)
    with pytest.raises(ParameterError, match='unknown parameter'):
        load_parameters(engine_torque=3)


# -- friction -----------------------------------------------------------------------

def test_table1_friction_lines_and_temperature_interpolation():
    new, worn = load_lining('new'), load_lining('worn')
    assert new(0.0, 20.0) == pytest.approx(0.48)
    assert new(5.0, 20.0) == pytest.approx(0.48 - 0.0210 * 5)
    assert worn(5.0, 60.0) == pytest.approx(0.31 - 0.00761 * 5)
    # halfway between the 40 and 60 degC lines
    assert new(2.0, 50.0) == pytest.approx(0.5 * ((0.49 - 0.0191 * 2) + (0.48 - 0.0178 * 2)))
    assert new(2.0, 150.0) == pytest.approx(0.47 - 0.0167 * 2)          # held beyond 90 degC
    assert new.static(20.0) == pytest.approx(0.48)


def test_user_lining_csv(tmp_path):
    path = tmp_path / 'lining.csv'
    path.write_text('temperature [degC],sliding_speed [m/s],friction_coefficient [-]\n'
                    '20,0,0.4\n20,10,0.3\n80,0,0.35\n80,10,0.3\n')
    lining = csv_lining(path)
    assert lining(5.0, 50.0) == pytest.approx(0.5 * (0.35 + 0.325))
    path.write_text('temperature [degC],sliding_speed [m/s],friction_coefficient [-]\n20,0,0.4\n20,x,1\n')
    with pytest.raises(LiningError, match='line 3'):
        csv_lining(path)


# -- stick-slip ---------------------------------------------------------------------

#: the overrides that switch the shipped engine off the flywheel of two_inertia_rig.yaml
#: (its comment names them): no mean torque, no harmonics, no idle governor, no motoring
NO_DRIVE_TORQUE = dict(engine_mean_torque_Nm=0.0, engine_harmonic_amplitudes_Nm=[],
                       engine_harmonic_phases_rad=[], idle_governor_max_torque_Nm=0.0,
                       engine_motoring_torque_Nm=0.0)


def constant_mu_rig(tmp_path, mu=0.4, **overrides):
    path = tmp_path / 'constant.csv'
    path.write_text('temperature [degC],sliding_speed [m/s],friction_coefficient [-]\n'
                    f'20,0,{mu}\n20,30,{mu}\n')
    return DrivelineSimulator.from_config(
        topology=data_path('two_inertia_rig.yaml'), lining=str(path),
        initial_engine_speed_rad_s=100.0,
        **{**NO_DRIVE_TORQUE,
           # a test motor, not an engine: no torque limit either (unused without a demand)
           'engine_full_load_torque_Nm': 1e6, 'engine_rated_speed_rad_s': 1e4,
           'engine_cutoff_speed_rad_s': 2e4, **overrides})


def test_two_inertia_rig_locks_at_the_closed_form_time(tmp_path):
    sim = constant_mu_rig(tmp_path)
    assert sim.step_s == sim.model_step.step_s == PERIOD       # at the model's step: the period
    clamp, mu = 2000.0, 0.4
    tf = sim.model.fp[kernel.F_TORQUE_PER_MU_N] * mu * clamp
    i1, i2 = 0.3, 0.045
    t_lock = 100.0 * i1 * i2 / ((i1 + i2) * tf)
    t = 0.0
    while sim.mode != FrictionMode.LOCKED:
        t = sim.advance(t + PERIOD, clamp, 20.0).t
    # the event is located inside the step: lock time to ~1e-12 s, not to the period
    t_event = t - PERIOD
    sim2 = constant_mu_rig(tmp_path)
    sim2.advance(t_event, clamp, 20.0)
    assert sim2.mode != FrictionMode.LOCKED
    assert t_event < t_lock <= t
    sample = sim.sample()
    common = 100.0 * i1 / (i1 + i2)                      # momentum is conserved
    assert sample.flywheel_speed == sample.disc_speed == pytest.approx(common, rel=1e-12)
    # friction work = the kinetic energy lost by the slip, closed form
    assert sample.friction_work == pytest.approx(0.5 * i1 * 100.0 ** 2 - 0.5 * (i1 + i2) * common ** 2,
                                                 rel=1e-10)
    # finer: bracket the lock time between consecutive 1 us periods
    sim3 = constant_mu_rig(tmp_path)
    sim3.advance(t_lock - 1e-9, clamp, 20.0)
    assert sim3.mode == FrictionMode.SLIPPING_FORWARD
    sim3.advance(t_lock + 1e-9, clamp, 20.0)
    assert sim3.mode == FrictionMode.LOCKED


def test_the_rig_with_the_shipped_idle_governor_is_not_the_closed_form(tmp_path):
    """What two_inertia_rig.yaml warns of: the closed form needs NO_DRIVE_TORQUE; the
    shipped idle governor and motoring torque, left on, hold the flywheel up and the
    lock-up comes ~2 % later (2.1 % at 2000 N, mu 0.4)."""
    clamp = 2000.0
    plain = constant_mu_rig(tmp_path)
    t_lock = 100.0 * 0.3 * 0.045 / ((0.3 + 0.045) * plain.model.fp[kernel.F_TORQUE_PER_MU_N] * 0.4 * clamp)
    plain.advance(t_lock + 1e-9, clamp, 20.0)
    assert plain.mode == FrictionMode.LOCKED
    shipped = load_parameters()
    governed = constant_mu_rig(tmp_path, idle_governor_max_torque_Nm=shipped.idle_governor_max_torque_Nm,
                               engine_motoring_torque_Nm=shipped.engine_motoring_torque_Nm)
    governed.advance(1.01 * t_lock, clamp, 20.0)
    assert governed.mode == FrictionMode.SLIPPING_FORWARD
    governed.advance(1.03 * t_lock, clamp, 20.0)
    assert governed.mode == FrictionMode.LOCKED


def test_rig_unlocks_when_the_torque_exceeds_the_capacity_and_relocks(tmp_path):
    sim = constant_mu_rig(tmp_path)
    t = 0.0
    for _ in range(200):
        t = sim.advance(t + PERIOD, 2000.0, 20.0).t
    assert sim.mode == FrictionMode.LOCKED
    # an engine torque beyond the static capacity breaks the lock; a torque below it holds
    cap = sim.model.fp[kernel.F_TORQUE_PER_MU_N] * 0.4 * 2000.0
    sim.advance(t + PERIOD, 2000.0, 20.0, 0.9 * cap * (0.3 + 0.045) / 0.045)
    assert sim.mode == FrictionMode.LOCKED
    s = sim.advance(t + 2 * PERIOD, 2000.0, 20.0, 1.1 * cap * (0.3 + 0.045) / 0.045)
    assert s.mode == FrictionMode.SLIPPING_FORWARD and s.slip_speed > 0
    assert sim.unlock_events == 1
    # the friction torque is continuous across the switch: kinetic = static at zero slip
    assert s.friction_torque == pytest.approx(cap, rel=1e-6)


def test_open_clutch_transmits_nothing(tmp_path):
    sim = constant_mu_rig(tmp_path)
    s = sim.advance(0.01, 0.0, 20.0)
    assert s.mode == FrictionMode.OPEN
    assert s.friction_torque == 0.0 and s.friction_work == 0.0
    assert s.disc_speed == 0.0


# -- the paper's engagement ---------------------------------------------------------

def test_default_scenario_locks_up_and_stays_locked(engagements):
    for lining, (sim, samples) in engagements.items():
        modes = np.array([int(s.mode) for s in samples])
        t = np.array([s.t for s in samples])
        (t_lock,) = lockup_times(t, modes)
        assert 0.2 < t_lock < 0.5, lining
        assert np.all(modes[t >= t_lock] == int(FrictionMode.LOCKED)), lining
        assert sim.lock_events == 1 and sim.unlock_events == 0, lining


def test_flywheel_and_disc_speeds_are_identical_while_locked(engagements):
    for _, samples in engagements.values():
        locked = [s for s in samples if s.mode == FrictionMode.LOCKED]
        assert len(locked) > 1000
        for s in locked:
            assert s.flywheel_speed == s.disc_speed          # bit-identical, not approx
            assert s.friction_power == 0.0


def test_energy_balance_closes_to_round_off(engagements):
    """engine work = kinetic + potential + damping loss + friction work + road-load work (the
    books integrate the powers with the method's own stages: what is left is its truncation
    error, up to 1.5e-13 relative, 1.5e-8 J, at the model's 1/6 ms step)."""
    for lining, (sim, samples) in engagements.items():
        e0 = 0.5 * 1.3 * 100.0 ** 2           # engine and flywheel at 100 rad/s, rest at rest
        for s in samples[::50] + samples[-1:]:
            books = (s.kinetic_energy - e0) + s.potential_energy + s.damping_loss \
                + s.friction_work + s.road_load_work
            assert s.engine_work - books == pytest.approx(0.0, abs=1e-11 * s.engine_work + 1e-8), lining
        assert samples[-1].friction_work > 1000.0


def test_new_lining_judders_more_than_the_worn_one(engagements):
    """Judder index of the log tools (clutch_bag.engagement): 5-20 Hz RMS of the disc
    acceleration over the 0.25 s before lock-up."""
    index = {}
    for lining, (_, samples) in engagements.items():
        t = np.array([s.t for s in samples])
        acc = np.array([s.alpha[2] for s in samples])
        modes = np.array([int(s.mode) for s in samples])
        index[lining] = judder_index(t, acc, lockup_times(t, modes)[-1])
        assert stick_slip_transitions(modes) == 1      # one lock-up, no stick-slip (README)
    assert index['new'] > 2.0 * index['worn'], index


def test_linearised_slip_mode_is_unstable_for_the_new_lining_only():
    """Negative mu-v slope beats the damping of the 12.9 Hz mode (the paper's explanation of take-up judder)."""
    from scipy.optimize import approx_fprime
    growth = {}
    for lining in ('new', 'worn'):
        sim = DrivelineSimulator.from_config(lining=lining, engine_harmonic_amplitudes_Nm=[0.0])
        n = len(sim.names)
        sim.v[:] = 0.0
        sim.v[:3] = [80.0, 80.0, 40.0]      # slipping forward at 40 rad/s
        sim.state[0]['mode'] = kernel.SLIP_FWD
        a, out = np.empty(n), np.empty(kernel.N_OUT)

        def f(y):
            kernel.rhs(y[:n].copy(), y[n:].copy(), kernel.SLIP_FWD, 5000.0, 20.0, sim.model, a, out)
            return np.concatenate([y[n:], a])
        y0 = np.concatenate([sim.q, sim.v])
        jac = np.array([approx_fprime(y0, lambda y, i=i: f(y)[i], 1e-6) for i in range(2 * n)])
        eig = np.linalg.eigvals(jac)
        near = eig[np.abs(np.abs(eig.imag) / (2 * np.pi) - 12.9) < 2.0]
        growth[lining] = near.real.max()
    assert growth['new'] > 0.0 > growth['worn'], growth


@pytest.mark.parametrize('method, step', [('rk4', 1e-5), ('dop853', 1e-4)])
def test_fixed_step_methods_match_a_tight_tolerance_reference(method, step):
    """Max disc-speed error over the engagement against adaptive DOP853 (rtol 1e-11)."""
    sim = DrivelineSimulator.from_config(lining='new', integration_method=method, step_s=step)
    ref = ReferenceSolver(DrivelineSimulator.from_config(lining='new'))
    n = len(sim.names)
    disc = sim.names.index('clutch_disc')
    worst = 0.0
    for k in range(450):
        clamp = table_a1_clamp_load(k * PERIOD)
        s = sim.advance((k + 1) * PERIOD, clamp, 20.0)
        y = ref.advance((k + 1) * PERIOD, clamp, 20.0)
        worst = max(worst, abs(s.disc_speed - y[n + disc]))
        assert int(s.mode) == ref.mode
    assert worst < 1e-8, worst          # measured 2.6e-10 (rk4) and 1.1e-10 (dop853)


def test_batch_run_is_bit_identical_to_period_by_period_advance():
    t_ends = np.arange(1, 401) * 1_000_000 / 1e9
    loads = np.array([table_a1_clamp_load(k * PERIOD) for k in range(400)])
    temps = np.linspace(20.0, 30.0, 400)
    batch = DrivelineSimulator.from_config(lining='new')
    records = batch.run(t_ends, loads, temps)
    single = DrivelineSimulator.from_config(lining='new')
    for k in range(400):
        single.advance(t_ends[k], loads[k], temps[k])
        np.testing.assert_array_equal(single.record(), records[k])


def test_batch_run_with_driver_inputs_per_period_is_bit_identical_to_advance():
    """Per-period engine demand (NaN: not commanded) and brake torque (above the maximum:
    clamped), written into a given array, as advance() with them once per period."""
    t_ends = np.arange(1, 401) * 1_000_000 / 1e9
    loads = np.array([table_a1_clamp_load(k * PERIOD) for k in range(400)])
    temps = np.full(400, 20.0)
    demands = np.where(np.arange(400) % 50 < 20, np.nan, np.linspace(-40.0, 150.0, 400))
    batch = DrivelineSimulator.from_config(lining='new')
    brakes = np.where(np.arange(400) > 300, 2.0 * batch.params.max_brake_torque_Nm, 0.0)
    out = np.empty((400, kernel.record_width(len(batch.names))))
    assert batch.run(t_ends, loads, temps, demands, brakes, out=out) is out
    single = DrivelineSimulator.from_config(lining='new')
    for k in range(400):
        single.advance(t_ends[k], loads[k], temps[k], None if np.isnan(demands[k]) else demands[k], brakes[k])
        np.testing.assert_array_equal(single.record(), out[k])
    np.testing.assert_array_equal(batch.model.u, single.model.u)
    with pytest.raises(ValueError, match='brake'):
        batch.run(t_ends + 1.0, loads, temps, demands, -brakes)


@pytest.mark.parametrize('method, limit', [('rk4', -2.785), ('dop853', -6.39)])
def test_real_stability_interval_of_the_methods(method, limit):
    """|R(z)| <= 1 on [limit, 0): the step bound h < limit / lambda of the overdamped mode."""
    from clutch_dynamics.methods import tableau
    from clutch_dynamics.stability import amplification
    tab = tableau(method)
    assert all(amplification(tab, z) <= 1 + 1e-12 for z in np.linspace(limit, -1e-3, 2000))
    assert amplification(tab, limit - 0.01) > 1


@pytest.mark.parametrize('method', ['rk4', 'dop853'])
def test_the_stability_polynomial_is_the_resolvent_form_and_bounds_the_region(method):
    """R(z) as a polynomial equals 1 + z b^T (I - z a)^-1 1 (a solve, at moderate z only),
    RK4's is the 4th-order Taylor polynomial of exp, and |R| > 1 beyond region_radius in
    every direction, so the bisection never needs a z outside it."""
    from clutch_dynamics.methods import tableau
    from clutch_dynamics.stability import amplification, region_radius, stability_polynomial
    a, b = tab = tableau(method)
    for z in (-0.5, -2.7 + 1.0j, -6.0 + 0.3j, 0.4 + 2.0j, -1.0 - 3.0j):
        resolvent = abs(1 + z * b @ np.linalg.solve(np.eye(b.size) - z * a, np.ones(b.size)))
        assert amplification(tab, z) == pytest.approx(resolvent, rel=1e-12)
    coefficients = stability_polynomial(tab)
    assert len(coefficients) == b.size + 1
    if method == 'rk4':
        assert coefficients == [1.0, 1.0, 0.5, 1 / 6, 1 / 24]
    radius = region_radius(coefficients)
    assert math.isfinite(radius)
    for angle in np.linspace(0.0, 2.0 * np.pi, 361):
        assert amplification(tab, radius * 1.0001 * np.exp(1j * angle)) > 1.0
    with pytest.raises(ValueError, match='strictly lower triangular'):
        stability_polynomial((np.eye(2), np.ones(2) / 2))


def test_modes_command_prints_both_configurations(capsys):
    from clutch_dynamics.modes_cli import main
    assert main(['--shapes']) == 0
    out = capsys.readouterr().out
    assert 'slipping clutch (9 coordinates)' in out and 'locked clutch (8 coordinates)' in out
    for f in ('4.13', '12.89', '46.85', '85.40', '115.53', '457.55', '563.08', '452.13'):
        assert f in out
    assert main(['--topology', '/nonexistent.yaml']) == 2
    assert 'cannot read' in capsys.readouterr().err


# -- the engine map and the brake (a session of minutes; the paper's take-off unchanged) ----

def test_the_papers_take_off_is_the_demanded_250_N_m_below_the_rated_speed():
    """The governor's maximum is below the take-off demand and the full-load curve is flat
    up to the rated speed, so the paper's take-off is computed exactly as without them."""
    fp = DrivelineSimulator.from_config().model.fp
    for speed in np.linspace(0.0, fp[kernel.F_RATED_SPEED], 200):
        assert kernel.engine_mean_torque(speed, 250.0, fp) == 250.0


def test_the_engine_holds_its_rev_limit_with_the_clutch_open_for_two_minutes():
    """16.3: the README's first command (the clutch open, the take-off throttle) used to run
    the engine up to 21 690 rad/s in 112 s; the full-load curve stops it at the cut-off."""
    sim = DrivelineSimulator.from_config()
    t = np.arange(1, 120_001) * 1e-3
    records = sim.run(t, np.zeros(t.size), np.full(t.size, 20.0))
    engine = records[:, kernel.R_SCALARS + len(sim.names)]          # its speed [rad/s]
    assert np.isfinite(records).all()
    cutoff = sim.params.engine_cutoff_speed_rad_s
    assert engine.max() < cutoff + 1.0 and engine[-10_000:].min() > sim.params.engine_rated_speed_rad_s


def test_closed_throttle_brings_the_engine_back_to_idle_and_the_governor_holds_it():
    sim = DrivelineSimulator.from_config(initial_engine_speed_rad_s=300.0)
    sim.set_driver_inputs(engine_torque_demand_Nm=-1000.0)        # limited to the motoring torque
    t = np.arange(1, 20_001) * 1e-3
    records = sim.run(t, np.zeros(t.size), np.full(t.size, 20.0))
    engine = records[:, kernel.R_SCALARS + len(sim.names)]
    # -40 N m on the 1.3 kg m^2 of engine and flywheel: about 31 rad/s^2 down to idle
    assert engine[int(5.0 / 1e-3)] == pytest.approx(300.0 - 5.0 * 40.0 / 1.3, rel=0.02)
    assert abs(engine[-5000:].mean() - 100.0) < 1.0 and engine[-5000:].std() < 1.0


def test_the_brake_stops_a_moving_vehicle_and_its_work_is_booked():
    sim = DrivelineSimulator.from_config(lining='worn')
    t = 0.0
    for k in range(1500):                       # a take-off: the paper's clamp load ramp
        t = (k + 1) * 1e-3
        sim.advance(t, min(10000.0, 20000.0 * t), 20.0)
    moving = sim.sample()
    assert moving.vehicle_speed > 2.0
    speeds = []
    for k in range(3000):                        # declutch, close the throttle, brake
        t += 1e-3
        speeds.append(sim.advance(t, 0.0, 20.0, -40.0, 3000.0).vehicle_speed)
    stopped = sim.sample()
    # the wheels' inertia is the vehicle's (Table A3: road wheel and half vehicle each)
    wheels_kg_m2 = sum(sim.topology.inertias[name] for name in ('left_wheel', 'right_wheel'))
    decel = 3000.0 * sim.params.wheel_radius_m / wheels_kg_m2
    assert speeds[int(moving.vehicle_speed / decel / 1e-3) + 200] < 0.05
    assert abs(stopped.vehicle_speed) < 1e-3 and min(speeds) > -1e-3     # stopped, no chatter
    e0 = 0.5 * 1.3 * 100.0 ** 2
    books = (stopped.kinetic_energy - e0) + stopped.potential_energy + stopped.damping_loss \
        + stopped.friction_work + stopped.road_load_work
    assert stopped.engine_work - books == pytest.approx(0.0, abs=1e-9 * stopped.engine_work + 1e-6)


# -- the model's step ---------------------------------------------------------------

def test_the_model_step_of_the_paper_driveline_is_a_sixth_of_the_period():
    """dop853 at 1 kHz: 1/6 ms (0.76 of its 220 us limit; 200 us would be 0.91 of it and
    err by 0.34 on the stiffest mode's decay); rk4: 1/17 ms inside its 96 us limit; the
    default simulator takes it, a step_s given takes precedence."""
    sim = DrivelineSimulator.from_config()
    chosen = sim.model_step
    assert chosen.steps_per_period == 6 and sim.step_s == 1e-3 / 6
    assert 219e-6 < chosen.stability_limit_s < 221e-6
    assert chosen.step_s <= stability.STABILITY_MARGIN * chosen.stability_limit_s
    assert chosen.amplification_error <= stability.AMPLIFICATION_TOLERANCE
    lambdas = stability.eigenvalues(sim.model, np.zeros(len(sim.names)), sim.v)
    assert stability.amplification_error(tableau('dop853'), 2e-4, lambdas) > stability.AMPLIFICATION_TOLERANCE
    assert DrivelineSimulator.from_config(integration_method='rk4').model_step.steps_per_period == 17
    assert DrivelineSimulator.from_config(step_s=1e-4).step_s == 1e-4
    assert DrivelineSimulator.from_config(period_s=2e-3).step_s == 2e-3 / 12


def test_the_model_step_of_the_two_inertia_rig_is_the_period():
    """No stiff mode (its eigenvalues are of order -20 1/s): one step per period, the
    step the closed-form lock-up is tested at (test_two_inertia_rig_locks_at_the_closed_form_time)."""
    sim = DrivelineSimulator.from_config(data_path('two_inertia_rig.yaml'))
    assert sim.model_step.steps_per_period == 1 and sim.step_s == 1e-3
    assert sim.model_step.stability_limit_s > 0.1


def test_the_dynamics_nodes_help_names_the_model_step_it_takes():
    from clutch_dynamics.dynamics_node import PARAMETERS
    text = PARAMETERS['step_s'].default_text
    assert f'{DrivelineSimulator.from_config().step_s:.6g} s' in text and '1/6 ms' in text


def test_advance_record_calls_the_kernel_without_its_dispatcher_and_any_row_gets_the_same_bits():
    contiguous, strided = DrivelineSimulator.from_config(), DrivelineSimulator.from_config()
    width = contiguous.record().size
    rows, columns = np.empty((3, width)), np.empty((width, 3))
    for k in range(3):
        t_end = (k + 1) * 1e-3
        assert contiguous.advance_record(t_end, 2000.0, 60.0, rows[k])
        assert strided.advance_record(t_end, 2000.0, 60.0, columns[:, k])   # the dispatcher's
    assert contiguous._advance_record is not None, 'the compiled entry point is kept'
    assert rows.tobytes() == np.ascontiguousarray(columns.T).tobytes()
