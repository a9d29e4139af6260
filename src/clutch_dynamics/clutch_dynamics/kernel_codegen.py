"""A Runge-Kutta step generated for one driveline topology and one method.

kernel.rk_step is generic: it loops over the shaft table, the road-load wheels and the
whole Butcher tableau, reading indices from arrays. This module writes the same step
as straight-line code, the way Modelica tools generate code from a flattened model:
  - the coordinate indices of the engine, the shafts, the wheels and the clutch are
    literals, and every stage's state and derivative is a scalar local;
  - only the tableau's non-zero coefficients appear, as exact float literals.
Parameter values (stiffness, damping, masses, the lining table, the inputs) are still
read from the model arrays, so one generated step serves every parameter set of a
topology (a sweep compiles once). The arithmetic is the generic step's, operation for
operation and in the same order, so both give the same numbers to the last bit (tests).

    integrator = generated_integrator(model, tableau('dop853'))
    integrator.advance(...)      # kernel.advance's signature and numbers, faster

The source is written to a per-user cache directory (CLUTCH_HIL_CACHE_DIR, else
$XDG_CACHE_HOME/clutch_hil, else ~/.cache/clutch_hil) under a name hashed from its own
text, and numba caches the compiled code beside it.
"""
import hashlib
import importlib.util
import inspect
import os
import sys
import warnings
from pathlib import Path

from . import kernel


def cache_dir():
    """Directory holding generated kernels (created on demand)."""
    base = os.environ.get('CLUTCH_HIL_CACHE_DIR')
    if not base:
        base = os.path.join(os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'),
                            'clutch_hil')
    return Path(base) / 'kernels'


class _Lines:
    def __init__(self):
        self.lines = []

    def __call__(self, indent, text):
        self.lines.append('    ' * indent + text)


def _rhs_lines(out, q, v, a, powers, layout):
    """kernel.rhs as statements on scalar names: stage state q, v (lists of names) into
    accelerations a and the powers (engine, damping, friction, road) named in `powers`.
    layout: (n, engine, shaft (a, b) pairs, wheels, driving, driven, harmonics), indices."""
    n, ie, shafts, wheels, i1, i2, harmonics = layout
    k = kernel
    p_engine, p_damp, p_friction, p_road = powers
    for i in range(n):
        out(1, f'{a[i]} = 0.0')
    out(1, f'crank = re * {q[ie]}')
    out(1, f'te = engine_mean_torque(re * {v[ie]}, u[{k.U_ENGINE_DEMAND}], fp)')
    for h in range(harmonics):
        out(1, f'te += harm[{h}, 0] * np.sin({h + 1} * fp[{k.F_FIRING}] * crank + harm[{h}, 1])')
    out(1, f'{a[ie]} += re * te')
    out(1, f'{p_engine} = te * re * {v[ie]}')
    out(1, f'{p_damp} = 0.0')
    for s, (ia, ib) in enumerate(shafts):
        out(1, f'rel_v = ra{s} * {v[ia]} - rb{s} * {v[ib]}')
        out(1, f'torque = k{s} * (ra{s} * {q[ia]} - rb{s} * {q[ib]}) + c{s} * rel_v')
        out(1, f'{a[ia]} -= ra{s} * torque')
        out(1, f'{a[ib]} += rb{s} * torque')
        out(1, f'{p_damp} += c{s} * rel_v * rel_v')
    out(1, f'{p_road} = 0.0')
    nw = len(wheels)
    if nw:
        out(1, 'mean_w = 0.0')
        for j, iw in enumerate(wheels):
            out(1, f'mean_w += wheel_r[{j}] * {v[iw]}')
        out(1, f'mean_w /= {nw}')
        out(1, f'speed = fp[{k.F_WHEEL_RADIUS}] * mean_w')
        out(1, f'force = (fp[{k.F_ROLLING_FORCE}] * saturating_tanh(speed / fp[{k.F_STANDSTILL}])')
        out(1, f'         + fp[{k.F_DRAG_FACTOR}] * speed * abs(speed) + fp[{k.F_GRADE_FORCE}])')
        out(1, f't_road = fp[{k.F_WHEEL_RADIUS}] * force')
        out(1, f't_brake = u[{k.U_BRAKE_TORQUE}] / {nw}')
        for j, iw in enumerate(wheels):
            out(1, f'{a[iw]} -= wheel_r[{j}] * t_road / {nw}')
            out(1, f'{p_road} += t_road / {nw} * wheel_r[{j}] * {v[iw]}')
            out(1, 'if t_brake != 0.0:')
            out(2, f'w_k = wheel_r[{j}] * {v[iw]}')
            out(2, f'tb = t_brake * saturating_tanh(fp[{k.F_WHEEL_RADIUS}] * w_k / fp[{k.F_BRAKE_STANDSTILL}])')
            out(2, f'{a[iw]} -= wheel_r[{j}] * tb')
            out(2, f'{p_road} += tb * w_k')
    out(1, f'slip = {v[i1]} - {v[i2]}')
    out(1, f'{p_friction} = 0.0')
    out(1, f'if mode == {k.LOCKED}:')
    out(2, f'common = ({a[i1]} + {a[i2]}) / (mass[{i1}] + mass[{i2}])')
    out(1, f'elif mode != {k.OPEN}:')
    out(2, f'mu_used = lining_mu(abs(slip) * fp[{k.F_SLIDING_RADIUS}], temperature, temps, speeds, mu)')
    out(2, f'tf = fp[{k.F_TORQUE_PER_MU_N}] * clamp_load * mu_used')
    out(2, f'if mode == {k.SLIP_BWD}:')
    out(3, 'tf = -tf')
    out(2, f'{a[i1]} -= tf')
    out(2, f'{a[i2]} += tf')
    out(2, f'{p_friction} = tf * slip')
    for i in range(n):
        out(1, f'{a[i]} /= mass[{i}]')
    out(1, f'if mode == {k.LOCKED}:')
    out(2, f'{a[i1]} = common')
    out(2, f'{a[i2]} = common')


def _combination(coefficients, terms):
    """'c0 * x0 + c1 * x1 ...' over the non-zero coefficients (the generic loop's order)."""
    parts = [f'{c!r} * {x}' for c, x in zip(coefficients, terms) if c != 0.0]
    return ' + '.join(parts) if parts else None


def _step_source(layout, a_tab, b_tab):
    """Source of rk_step: kernel.rk_step with the right-hand side written out for every
    stage and each stage's state and derivatives in scalar locals, over the non-zero
    coefficients. (Arrays of stage derivatives with a loop per combination, for the
    compiler to vectorise, measured 10 % slower.)"""
    n, shafts = layout[0], layout[2]
    stages = len(b_tab)
    out = _Lines()
    out(0, '@njit(cache=True, _nrt=False)')
    out(0, 'def rk_step(q, v, w, h, mode, clamp_load, temperature, model, work, q_new, v_new, w_new):')
    out(1, 'fp, mass, shaft_par, wheel_r, harm = model.fp, model.mass, model.shaft_par, model.wheel_r, model.harm')
    out(1, 'temps, speeds, mu, u = model.temps, model.speeds, model.mu, model.u')
    out(1, f're = fp[{kernel.F_ENGINE_RATIO}]')
    for s in range(len(shafts)):
        out(1, f'ra{s}, rb{s}, k{s}, c{s} = (shaft_par[{s}, 0], shaft_par[{s}, 1], '
               f'shaft_par[{s}, 2], shaft_par[{s}, 3])')
    for i in range(n):
        out(1, f'q{i} = q[{i}]')
        out(1, f'v{i} = v[{i}]')
    for s in range(stages):
        for i in range(n):
            dq = _combination(a_tab[s][:s], [f'kq{j}_{i}' for j in range(s)])
            dv = _combination(a_tab[s][:s], [f'ka{j}_{i}' for j in range(s)])
            out(1, f'sq{i} = q{i} + h * ({dq})' if dq else f'sq{i} = q{i}')
            out(1, f'kq{s}_{i} = v{i} + h * ({dv})' if dv else f'kq{s}_{i} = v{i}')
        _rhs_lines(out, [f'sq{i}' for i in range(n)], [f'kq{s}_{i}' for i in range(n)],
                   [f'ka{s}_{i}' for i in range(n)], [f'kw{s}_{j}' for j in range(4)], layout)
    for i in range(n):
        dq = _combination(b_tab, [f'kq{s}_{i}' for s in range(stages)])
        dv = _combination(b_tab, [f'ka{s}_{i}' for s in range(stages)])
        out(1, f'q_new[{i}] = q{i} + h * ({dq})')
        out(1, f'v_new[{i}] = v{i} + h * ({dv})')
    for j in range(4):
        dw = _combination(b_tab, [f'kw{s}_{j}' for s in range(stages)])
        out(1, f'w_new[{j}] = w[{j}] + h * ({dw})')
    return out.lines


# kernel functions that call rk_step, directly or through each other: the generated module
# compiles their own source (the kernel's, not a copy kept here) against the generated step
LOOP_FUNCTIONS = ('_locate_event', 'advance', 'advance_record', 'run_periods')


def integrator_source(model, tab):
    """Python source of a module with the generated rk_step and the kernel's integration
    loop (LOOP_FUNCTIONS) compiled against it, for a compiled model and a tableau (a, b)."""
    ip, shaft_idx, wheel_idx, harm = model.ip, model.shaft_idx, model.wheel_idx, model.harm
    a_tab = [[float(x) for x in row] for row in tab[0]]
    b_tab = [float(x) for x in tab[1]]
    # numba's cache of this module is keyed on its own file only, yet the compiled loops
    # inline kernel functions (rhs, the events, record_row): any change of kernel.py must
    # give a new module, so its hash is part of the text (and so of the file name)
    kernel_hash = hashlib.sha256(inspect.getsource(kernel).encode()).hexdigest()[:16]
    head = ['"""Generated by clutch_dynamics.kernel_codegen from the model\'s topology and the',
            f'method\'s tableau, for kernel.py {kernel_hash}; do not edit."""',
            'import numpy as np',
            'from numba import njit',
            'from clutch_dynamics import kernel as _kernel',
            '',
            'globals().update({k: v for k, v in vars(_kernel).items() if not k.startswith("__")})',
            '', '']
    layout = (int(ip[kernel.I_N]), int(ip[kernel.I_ENGINE]),
              [(int(a), int(b)) for a, b in shaft_idx], [int(i) for i in wheel_idx],
              int(ip[kernel.I_DRIVING]), int(ip[kernel.I_DRIVEN]), int(harm.shape[0]))
    step = _step_source(layout, a_tab, b_tab)
    loop = [inspect.getsource(getattr(kernel, name).py_func) for name in LOOP_FUNCTIONS]
    return '\n'.join(head + step + ['', ''] + ['\n\n'.join(loop)]) + '\n'


_LOADED = {}


def generated_integrator(model, tab):
    """A module with advance(), advance_record() and run_periods() (the kernel's signatures) whose steps are
    the rk_step generated for this model's topology and this tableau; the generic kernel
    module itself (same numbers, slower) when the cache directory cannot be written."""
    source = integrator_source(model, tab)
    digest = hashlib.sha256(source.encode()).hexdigest()[:20]
    if digest in _LOADED:
        return _LOADED[digest]
    path = cache_dir() / f'integrator_{digest}.py'
    try:
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f'.{os.getpid()}.tmp')
            tmp.write_text(source)
            os.replace(tmp, path)        # atomic: parallel workers never read half a file
    except OSError as error:
        warnings.warn(f'cannot write the generated kernel to {path.parent} ({error}); using '
                      f'the generic kernel (set CLUTCH_HIL_CACHE_DIR to a writable directory)')
        _LOADED[digest] = kernel
        return kernel
    name = f'clutch_dynamics_generated_{digest}'
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _LOADED[digest] = module
    return module
