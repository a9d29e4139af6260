"""The same numbers on every x86 CPU, whichever kernels numpy's OpenBLAS picks for it.

numpy's wheels choose OpenBLAS's kernels from the CPU at import (Haswell on most AVX2
machines, AMD's included; Sandybridge on AVX-only ones), and a numeric path that works with
one can fail with another: a complex linear solve at h lambda = -3e4 raised
"Singular matrix" inside the Haswell and Zen kernels, so a step beyond the stability limit
gave an error instead of the StepStabilityWarning. Each kernel is forced here with
OPENBLAS_CORETYPE in a subprocess (checked by asking OpenBLAS which core it runs), the pure
tests that reach numpy's and scipy's linear algebra pass under each, and the stability limit
of the paper's driveline is the same under all of them. The subprocesses of a kind run side
by side.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow        # subprocess test runs: the second tier

REPO = Path(__file__).resolve().parents[1]
#: OPENBLAS_CORETYPE -> the core OpenBLAS then reports (its Zen kernels are named Haswell)
KERNELS = {'Haswell': 'Haswell', 'Zen': 'Haswell', 'Sandybridge': 'Sandybridge'}
#: the pure test modules whose numbers pass through numpy.linalg, scipy.linalg or matmul
LINEAR_ALGEBRA_TESTS = ('src/clutch_dynamics/test/test_dynamics_model.py',
                        'src/clutch_thermal/test/test_thermal_model.py',
                        'src/clutch_bringup/test/test_paper_scenarios.py',
                        'src/clutch_bringup/test/test_coupled_metrics.py')

FIGURES = r'''
import ctypes, glob, json, os, warnings
import numpy as np
from clutch_dynamics import stability
from clutch_dynamics.methods import tableau
from clutch_dynamics.simulator import DrivelineSimulator
from clutch_dynamics.modes import elastic_frequencies_hz, slipping_modes
lib = ctypes.CDLL(glob.glob(os.path.join(os.path.dirname(np.__file__) + '.libs',
                                         'libscipy_openblas64_*.so'))[0])
lib.scipy_openblas_get_corename64_.restype = ctypes.c_char_p
sim = DrivelineSimulator.from_config()
lambdas = stability.eigenvalues(sim.model, sim.q, sim.v)
with warnings.catch_warnings(record=True) as said:
    warnings.simplefilter('always', stability.StepStabilityWarning)
    DrivelineSimulator.from_config(step_s=2.5e-4)
print(json.dumps({
    'core': lib.scipy_openblas_get_corename64_().decode(),
    'limits': {m: stability.stable_step_limit(tableau(m), lambdas) for m in ('dop853', 'rk4')},
    'frequencies': [float(f) for f in elastic_frequencies_hz(slipping_modes(sim.topology))],
    'warnings': [str(w.message) for w in said]}))
'''


def run_under(cores, argv):
    """{core: CompletedProcess} of argv run under each OPENBLAS_CORETYPE, all at once (the
    test process only waits meanwhile)."""
    running = {}
    for core in cores:
        env = {**os.environ, 'OPENBLAS_CORETYPE': core, 'OPENBLAS_NUM_THREADS': '1'}
        running[core] = subprocess.Popen([sys.executable, *argv], cwd=REPO, env=env, text=True,
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    done = {}
    try:
        for core, process in running.items():
            stdout, stderr = process.communicate(timeout=600)
            done[core] = subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr)
    finally:                      # a time-out leaves none of them running
        for process in running.values():
            process.kill()
    return done


@pytest.fixture(scope='module')
def figures():
    found = {}
    for core, done in run_under(KERNELS, ['-c', FIGURES]).items():
        assert done.returncode == 0, f'OPENBLAS_CORETYPE={core}:\n{done.stderr}'
        found[core] = json.loads(done.stdout.splitlines()[-1])
    return found


@pytest.fixture(scope='module')
def linear_algebra_runs():
    """The linear algebra tests under each distinct kernel: Zen's kernels are Haswell's
    (test_each_kernel_is_really_the_one_forced), so a third run would repeat the first."""
    return run_under(sorted(set(KERNELS.values())),
                     ['-m', 'pytest', '-q', '-p', 'no:cacheprovider', '-o', 'addopts=',
                      *LINEAR_ALGEBRA_TESTS])


def test_each_kernel_is_really_the_one_forced(figures):
    assert {core: f['core'] for core, f in figures.items()} == KERNELS


def test_the_stability_limit_and_the_warning_are_the_same_under_every_kernel(figures):
    for core, f in figures.items():
        assert f['limits']['dop853'] == pytest.approx(2.20e-4, rel=2e-3), core
        assert f['limits']['rk4'] == pytest.approx(9.59e-5, rel=2e-3), core
        assert len(f['warnings']) == 1 and 'stability limit of dop853 on this driveline, 0.00022 s' \
            in f['warnings'][0], core
    first = next(iter(figures.values()))
    for core, f in figures.items():
        for method, limit in f['limits'].items():     # eigenvalues may differ in the last bits
            assert limit == pytest.approx(first['limits'][method], rel=1e-3), (core, method)
        assert f['frequencies'] == pytest.approx(first['frequencies'], rel=1e-12), core


@pytest.mark.parametrize('core', sorted(set(KERNELS.values())))
def test_the_pure_linear_algebra_tests_pass_under_the_kernel(linear_algebra_runs, core):
    done = linear_algebra_runs[core]
    assert done.returncode == 0, f'OPENBLAS_CORETYPE={core}:\n{done.stdout[-4000:]}'
