"""The coupled loop compiled: a whole offline coupled run (dynamics, thermal network,
coupling rule, energy books) in one numba call instead of a Python round per period.

clutch_bringup.coupled.simulate calls ``loop_for(simulator).run_blocks(...)``. The loop is
the one coupling rule of clutch_dynamics.period_protocol written over flat arrays, period
for period what the Python path (LockstepCoupling, the simulator, ThermalNetwork.advance)
computes, to the last bit (tests):
  - the periods of one thermal coupling block of N periods hold the lining temperature
    stamped at the block's start: the disc temperature of the thermal row of that period
    (the network's initial one for the first block); a non-finite one is not taken, the
    block holds the one before (LockstepCoupling.offer_temperature);
  - the dynamics advance the block's periods with their commands held (the clamp load
    and the driver inputs in force: the input guard's decisions, made before the call)
    through the integrator's own advance() and record_row(): the four energy books are
    the kernel's;
  - a block whose state is not finite anywhere stops the run (the Divergence of the
    first such period); otherwise the thermal network advances every period of the block
    with network_step.advance, the step ThermalNetwork.advance calls, from the period's
    friction work and face speeds.
The packages stay apart: clutch_dynamics and clutch_thermal know nothing of each other; this
module takes the compiled pieces of both. run_blocks here is compiled against the generic
kernel (generated_step=False); for the step generated for a topology (kernel_codegen) its
source is compiled again in a module whose globals are that integrator's, written to the
kernels' cache directory under a name hashed from its text (which carries hashes of the
sources it inlines, so a changed kernel, step or loop never loads a stale compiled loop).
"""
import hashlib
import importlib.util
import inspect
import math
import os
import sys
from pathlib import Path

from numba import njit

from clutch_dynamics import kernel, kernel_codegen
from clutch_dynamics.kernel import (R_SCALARS, R_W_FRICTION, U_BRAKE_TORQUE, U_ENGINE_DEMAND,
                                    advance, all_finite, record_row)
from clutch_thermal import convection, network_step
from clutch_thermal.network_step import (S_CONDUCTED_OUT, S_CONVECTED, S_DISC, S_FLYWHEEL,
                                         S_GENERATED, S_PRESSURE_PLATE, S_STORED)
from clutch_thermal.network_step import advance as thermal_advance

# return codes of run_blocks (with the period index): done, the dynamics diverged in that
# period, or the thermal step refused it (THERMAL + its network_step code)
DONE, DIVERGED, THERMAL = 0, 1, 10
#: the float64 fields of a thermal row (coupled.THERMAL_FIELDS) in the network state
THERMAL_SLOTS = (S_DISC, S_FLYWHEEL, S_PRESSURE_PLATE, S_GENERATED, S_STORED, S_CONVECTED,
                 S_CONDUCTED_OUT)
_D, _F, _P, _G, _S, _C, _O = THERMAL_SLOTS


@njit(cache=True, _nrt=False)
def run_blocks(q, v, w, state, t0, t_ends, h, clamp_loads, demands, brakes, model, work, buf,
               wbuf, coupling_periods, default_temperature, thermal_state, thermal_coefficients,
               i_flywheel, i_disc, dynamics, thermal):
    """Advance len(t_ends) periods from t0 [s] in thermal coupling blocks of coupling_periods
    (module doc). Period k ends at t_ends[k] [s] and holds clamp_loads[k] [N], demands[k]
    and brakes[k] [N m] (the commands in force); dynamics[k + 1] gets its record row and,
    with a thermal network (thermal_state of size > 0), thermal[k + 1] its row
    (THERMAL_SLOTS); thermal[0, 0] is the temperature of the first block. Without a network
    every block holds default_temperature [degC]. Returns (code, period): (DONE, periods),
    (DIVERGED, first non-finite period) or (THERMAL + network_step code, period refused)."""
    periods = t_ends.size
    coupled = thermal_state.size > 0
    omega = R_SCALARS + q.size
    temperature = default_temperature
    t_start = t0
    first = 0
    while first < periods:
        end = min(first + coupling_periods, periods)
        if coupled and math.isfinite(thermal[first, 0]):
            temperature = thermal[first, 0]      # stamped at the block's start
        for k in range(first, end):
            model.u[U_ENGINE_DEMAND] = demands[k]
            model.u[U_BRAKE_TORQUE] = brakes[k]
            advance(q, v, w, state, t_start, t_ends[k], h, clamp_loads[k], temperature, model,
                    work, buf, wbuf)
            record_row(t_ends[k], q, v, w, state, clamp_loads[k], temperature, model, work,
                       dynamics[k + 1])
            t_start = t_ends[k]
        for k in range(first, end):
            if not all_finite(dynamics[k + 1]):
                return DIVERGED, k
        if coupled:
            for k in range(first, end):
                row = dynamics[k + 1]
                code = thermal_advance(thermal_state, thermal_coefficients, t_ends[k],
                                       row[R_W_FRICTION], row[omega + i_flywheel],
                                       row[omega + i_disc])
                if code != 0:
                    return THERMAL + code, k
                out = thermal[k + 1]
                out[0] = thermal_state[_D]
                out[1] = thermal_state[_F]
                out[2] = thermal_state[_P]
                out[3] = thermal_state[_G]
                out[4] = thermal_state[_S]
                out[5] = thermal_state[_C]
                out[6] = thermal_state[_O]
        first = end
    return DONE, periods


def _source_hash(*modules):
    return hashlib.sha256(''.join(inspect.getsource(m) for m in modules).encode()).hexdigest()[:16]


def loop_source(integrator):
    """Source of a module with run_blocks compiled against a generated integrator module."""
    inlined = _source_hash(sys.modules[__name__], network_step, convection)
    head = ['"""Generated by clutch_bringup.coupled_loop: run_blocks against the integrator',
            f'{integrator.__name__}, for coupled_loop, network_step and convection {inlined};',
            'do not edit."""',
            'import math',
            'import sys',
            'from numba import njit',
            'import clutch_bringup.coupled_loop as _loop',
            '',
            'globals().update({k: v for k, v in vars(_loop).items() if not k.startswith("__")})',
            f'globals().update({{k: v for k, v in vars(sys.modules[{integrator.__name__!r}]).items()',
            '                    if not k.startswith("__")})',
            '', '']
    return '\n'.join(head) + inspect.getsource(run_blocks.py_func)


_LOADED = {}


def loop_for(integrator):
    """A module whose run_blocks advances with this integrator (a simulator's: the kernel
    module itself, or a module of kernel_codegen.generated_integrator)."""
    if integrator is kernel:
        return sys.modules[__name__]
    if integrator.__name__ in _LOADED:
        return _LOADED[integrator.__name__]
    source = loop_source(integrator)
    digest = hashlib.sha256(source.encode()).hexdigest()[:20]
    path = kernel_codegen.cache_dir() / f'coupled_loop_{digest}.py'
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(source)
        os.replace(tmp, path)            # atomic: parallel workers never read half a file
    name = f'clutch_bringup_coupled_loop_{digest}'
    spec = importlib.util.spec_from_file_location(name, Path(path))
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _LOADED[integrator.__name__] = module
    return module
