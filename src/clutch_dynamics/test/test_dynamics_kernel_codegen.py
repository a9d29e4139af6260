"""The Runge-Kutta step generated for a topology (kernel_codegen) against the generic
kernel: the same numbers to the last bit, for every shipped topology, both methods,
every friction mode and the driver inputs; compiled once and then loaded from the cache."""
import os
import subprocess
import sys

import numpy as np
import pytest

from clutch_dynamics import kernel
from clutch_dynamics.parameters import data_path
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_dynamics.stability import StepStabilityWarning

PERIOD_S = 1e-3


def paper_inputs(periods):
    """Table A1's clamp loads over 0.5 s, held, then released; temperature rising."""
    t = np.arange(periods) * PERIOD_S
    loads = np.interp(t, [0.0, 0.5, 1.2, 1.3], [400.0, 10000.0, 10000.0, 0.0])
    return (np.arange(1, periods + 1) * PERIOD_S, loads, np.linspace(20.0, 80.0, periods))


def both(**config):
    return (DrivelineSimulator.from_config(generated_step=False, **config),
            DrivelineSimulator.from_config(generated_step=True, **config))


@pytest.mark.parametrize('method, step_s', [('dop853', 1e-4), ('rk4', 2e-5)])
@pytest.mark.parametrize('lining', ['new', 'worn'])
def test_the_generated_step_gives_the_generic_kernels_numbers(method, step_s, lining):
    generic, generated = both(lining=lining, integration_method=method, step_s=step_s)
    assert generated.integrator is not kernel and generic.integrator is kernel
    inputs = paper_inputs(1500)
    a, b = generic.run(*inputs), generated.run(*inputs)
    modes = set(a[:, kernel.R_MODE].astype(int))
    assert {kernel.OPEN, kernel.LOCKED} <= modes and modes & {kernel.SLIP_FWD, kernel.SLIP_BWD}
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(generic.state, generated.state)   # events, steps


@pytest.mark.parametrize('topology', ['gkinis2017_4dof.yaml', 'two_inertia_rig.yaml'])
def test_other_topologies_generate_their_own_step(topology):
    # rk4: its 4-stage step compiles in a quarter of dop853's time (about 45 s cold)
    generic, generated = both(topology=data_path(topology), integration_method='rk4', step_s=2e-5)
    inputs = paper_inputs(800)
    np.testing.assert_array_equal(generic.run(*inputs), generated.run(*inputs))


def test_engine_demand_and_brake_inputs_take_the_same_path():
    """Take off, then declutch, close the throttle and brake (the tanh brake term)."""
    generic, generated = both(lining='worn')
    for sim in (generic, generated):
        for k in range(1200):
            sim.advance((k + 1) * PERIOD_S, min(10000.0, 20000.0 * k * PERIOD_S), 20.0)
        for k in range(1200, 2400):
            sim.advance((k + 1) * PERIOD_S, 0.0, 20.0, -40.0, 3000.0)
    np.testing.assert_array_equal(generic.record(), generated.record())
    assert abs(generated.sample().vehicle_speed) < 1e-3


def test_event_location_bisects_a_flat_secant():
    """dop853 past its stability limit (250 us, which the simulator warns about) once
    stopped with ZeroDivisionError: a mode
    entered at zero slip has f_lo = 0, a trial landed on f = 0 exactly, and the secant
    divided by f_hi - f_lo = 0. Forced here with sign 0 (every trial's margin is 0)."""
    with pytest.warns(StepStabilityWarning, match=r'dop853 on this driveline, 0.00022 s'):
        DrivelineSimulator.from_config(lining='new', step_s=2.5e-4)
    sim = DrivelineSimulator.from_config(lining='new', generated_step=False)
    n = len(sim.names)
    qt, vt, wt = np.empty(n), np.empty(n), np.empty(4)
    tau, steps = kernel._locate_event(0, 0.0, 0.0, -1.0, sim.q, sim.v, sim.w, 1e-4,
                                      kernel.SLIP_FWD, 500.0, 20.0, sim.model, sim._work,
                                      qt, vt, wt)
    assert 0.0 < tau <= 1e-4 * 1e-13 and steps > 1


@pytest.mark.slow
def test_a_second_process_loads_the_compiled_step_from_the_cache(tmp_path):
    """A node starting up must not compile: the generated module and numba's cache of it
    (and of the kernel's loop compiled against it) are found on disk."""
    env = dict(os.environ, CLUTCH_HIL_CACHE_DIR=str(tmp_path), NUMBA_DEBUG_CACHE='1')
    script = ('import sys\n'
              'import numpy as np\n'
              'from clutch_dynamics.simulator import DrivelineSimulator\n'
              'sim = DrivelineSimulator.from_config(topology=sys.argv[1],\n'
              '                                     integration_method="rk4", step_s=2e-5)\n'
              'sim.run(np.array([1e-3]), np.array([500.0]), np.array([20.0]))\n'
              'print(type(sim.integrator).__name__, sim.integrator.__file__)\n')

    def run():
        done = subprocess.run([sys.executable, '-c', script, str(data_path('two_inertia_rig.yaml'))],
                              env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return done.stdout
    first = run()
    assert str(tmp_path) in first and 'data saved' in first     # compiled and cached
    second = run()
    generated = [line for line in second.splitlines() if str(tmp_path) in line and 'saved' in line]
    assert not generated, generated
    assert 'data loaded' in second


def test_saturating_tanh_is_the_compiled_tanh_to_the_last_bit():
    from numba import njit

    @njit
    def both(x, out):
        for i in range(x.size):
            out[0, i] = kernel.saturating_tanh(x[i])
            out[1, i] = np.tanh(x[i])
    x = np.concatenate([np.linspace(-40.0, 40.0, 400_001), [kernel.TANH_SATURATION, 1e300]])
    out = np.empty((2, 2 * x.size))
    both(np.concatenate([x, -x]), out)
    np.testing.assert_array_equal(out[0], out[1])


def test_an_unwritable_cache_falls_back_to_the_generic_kernel(tmp_path, monkeypatch):
    from clutch_dynamics import kernel_codegen
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    monkeypatch.setenv('CLUTCH_HIL_CACHE_DIR', str(blocker))
    monkeypatch.setattr(kernel_codegen, '_LOADED', {})
    with pytest.warns(UserWarning, match='generic kernel'):
        sim = DrivelineSimulator.from_config(lining='new')
    assert sim.integrator is kernel


@pytest.mark.parametrize('method, stable_s, unstable_s', [('dop853', 2.1e-4, 2.3e-4),
                                                          ('rk4', 9.4e-5, 9.8e-5)])
def test_the_stability_limit_of_the_papers_driveline(method, stable_s, unstable_s):
    """220 us for dop853 and 96 us for rk4 against the -2.9e4 1/s overdamped mode."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter('error', StepStabilityWarning)
        DrivelineSimulator.from_config(integration_method=method, step_s=stable_s)
    with pytest.warns(StepStabilityWarning, match='-2.9e\\+04 1/s'):
        DrivelineSimulator.from_config(integration_method=method, step_s=unstable_s)


def test_the_generated_module_is_renamed_when_the_kernel_changes(monkeypatch):
    """numba keys its cache of the generated module on that file alone, while the compiled
    loops inline kernel functions (rhs, record_row): a kernel.py edit must give a new file."""
    import inspect as inspect_module
    from clutch_dynamics import kernel_codegen
    from clutch_dynamics.methods import tableau
    model = DrivelineSimulator.from_config(generated_step=False).model
    before = kernel_codegen.integrator_source(model, tableau('rk4'))
    real = inspect_module.getsource
    monkeypatch.setattr(kernel_codegen.inspect, 'getsource',
                        lambda obj: real(obj) + ('# edited\n' if obj is kernel else ''))
    assert kernel_codegen.integrator_source(model, tableau('rk4')) != before
