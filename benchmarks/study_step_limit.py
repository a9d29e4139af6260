"""Study: what bounds the offline kernel's step, stability or accuracy (the 300x target).

Runs bench_dynamics' scenario (2 s: the Fig. 2 loads over 0.5 s, then locked; new
lining, 20 degC, 1 ms input periods) on two drivelines:
  - the paper's, whose two stiffest modes are overdamped (about -2.9e4 and -1.5e4 1/s:
    the small gearbox-side inertias between heavily damped shafts);
  - a probe, the same driveline with the gearbox-side inertias (gearbox input, gearbox,
    differential input, differential) times --inertia-scale, which moves those two modes
    to about -1.8e3 1/s at the default 20 and leaves the others nearly as they are (a
    numerical probe, not a truck);
and prints, for dop853 and RK4 at several steps, the max disc-speed error against a
solve_ivp reference (DOP853, rtol = atol = 1e-13) of the same driveline. A step past the
method's stability limit is not run (it chatters, locks and unlocks, and crawls).

What it shows (2026-12-17): on the paper's driveline dop853 is at its error floor
(1.2e-10 rad/s) at 1/6 ms, 1.5e-7 at 200 us, and is stable only to 220 us; on the probe it
holds 1.0e-10 rad/s up to 0.5 ms (4e-9 at 1 ms). So a method that took the stiff modes
exactly and kept dop853's 8th order could take steps three times as long; one of 4th order
could not (RK4 on the probe: 3.3e-10 at 25 us, 4.0e-9 at 50 us).

    source scripts/env.sh && python benchmarks/study_step_limit.py [--inertia-scale 20]
"""
import argparse
import tempfile
from pathlib import Path

import numpy as np
import yaml

from bench_dynamics import fixed_step, reference_disc_speed
from clutch_dynamics import stability
from clutch_dynamics.methods import tableau
from clutch_dynamics.parameters import DEFAULT_TOPOLOGY, data_path
from clutch_dynamics.simulator import DrivelineSimulator

GEARBOX_SIDE = ('gearbox_input', 'gearbox', 'differential_input', 'differential')
STEPS_S = {'dop853': (1e-3 / 6, 2e-4, 2.5e-4, 5e-4, 1e-3), 'rk4': (2.5e-5, 5e-5, 1e-4)}


def probe_topology(scale, directory):
    """The paper's topology file with the gearbox-side inertias times scale, in directory."""
    data = yaml.safe_load(Path(data_path(DEFAULT_TOPOLOGY)).read_text())
    for name in GEARBOX_SIDE:
        data['inertias'][name] *= scale
    path = Path(directory) / 'probe_topology.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def study(label, topology):
    sim = DrivelineSimulator.from_config(topology, lining='new')
    lambdas = stability.eigenvalues(sim.model, sim.q, sim.v)
    clutch_open = lambdas[:lambdas.size // 2]          # eigenvalues() lists OPEN, then LOCKED
    stiffest = sorted(lam.real for lam in clutch_open if lam.imag == 0)[:2]
    print(f'\n{label}: stiffest modes {stiffest[0]:.3g}, {stiffest[1]:.3g} 1/s (clutch open)')
    truth, _ = reference_disc_speed(1e-13, topology)
    print(f'{"method":>8} {"step [us]":>9} {"max |d omega_disc| [rad/s]":>27}')
    for method, steps in STEPS_S.items():
        limit = stability.stable_step_limit(tableau(method), lambdas)
        for step in steps:
            if step > limit:
                print(f'{method:>8} {step * 1e6:>9.1f} {"past the stability limit":>27} '
                      f'({limit * 1e6:.0f} us): not run')
                continue
            disc, _, _ = fixed_step(method, step, repeats=1, topology=topology)
            print(f'{method:>8} {step * 1e6:>9.1f} {np.max(np.abs(disc - truth)):>27.2e}', flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--inertia-scale', type=float, default=20.0,
                        help="factor on the probe's gearbox-side inertias (default 20)")
    options = parser.parse_args()
    study("the paper's driveline", None)
    with tempfile.TemporaryDirectory() as directory:
        study(f'probe: gearbox-side inertias x {options.inertia_scale:g}',
              probe_topology(options.inertia_scale, directory))


if __name__ == '__main__':
    main()
