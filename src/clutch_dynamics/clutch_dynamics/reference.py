"""Tight-tolerance reference solution of the same model with scipy's solve_ivp.

Used to measure the accuracy of the fixed-step kernel (tests, benchmarks): the same
right-hand side (kernel.rhs), integrated with an adaptive method per input period, with
the stick-slip switches as solve_ivp events (slip = 0 while slipping, |locked torque| =
capacity while locked). Slow: a reference, not a simulator. Limit: a slip mode entered
at zero slip (after an unlock or a reversal) is not checked for another zero crossing
before the end of that period.
"""
import numpy as np
from scipy.integrate import solve_ivp

from . import kernel
from .methods import tableau


class ReferenceSolver:
    """Integrates a DrivelineSimulator's model (and state) with solve_ivp."""

    def __init__(self, simulator, method='DOP853', rtol=1e-11, atol=1e-11):
        self.model = simulator.model
        self.n = len(simulator.names)
        self.method, self.rtol, self.atol = method, rtol, atol
        self.t = simulator.t
        self.y = np.concatenate([simulator.q, simulator.v, simulator.w])
        self.mode = int(simulator.state[0]['mode'])
        self._work = kernel.make_workspace(self.n, tableau(simulator.params.integration_method))
        self._a = np.empty(self.n)
        self._out = np.empty(kernel.N_OUT)
        ip = self.model.ip
        self._i1, self._i2 = ip[kernel.I_DRIVING], ip[kernel.I_DRIVEN]
        self.evaluations = 0

    def _f(self, t, y, clamp_load, temperature):
        n = self.n
        q, v = y[:n], y[n:2 * n]
        kernel.rhs(q, v, self.mode, clamp_load, temperature, self.model, self._a, self._out)
        self.evaluations += 1
        return np.concatenate([v, self._a, self._out[kernel.O_P_ENGINE:kernel.O_P_ENGINE + 4]])

    def _locked_margin(self, y, clamp_load, temperature):
        n = self.n
        q, v = np.ascontiguousarray(y[:n]), np.ascontiguousarray(y[n:2 * n])
        need = kernel.locked_torque(q, v, clamp_load, temperature, self.model, self._work)
        return kernel.static_capacity(clamp_load, temperature, self.model) - abs(need), need

    def _mode_at_zero_slip(self, clamp_load, temperature):
        margin, need = self._locked_margin(self.y, clamp_load, temperature)
        if margin >= 0.0:
            return kernel.LOCKED
        return kernel.SLIP_FWD if need > 0 else kernel.SLIP_BWD

    def advance(self, t_end, clamp_load, temperature):
        """Integrate to t_end [s] holding the inputs; returns the state vector (q, v, w)."""
        n, i1, i2 = self.n, self._i1, self._i2
        if clamp_load <= 0.0:
            self.mode = kernel.OPEN
        elif self.mode == kernel.OPEN:
            slip = self.y[n + i1] - self.y[n + i2]
            self.mode = (kernel.SLIP_FWD if slip > 0 else kernel.SLIP_BWD) if slip != 0 \
                else self._mode_at_zero_slip(clamp_load, temperature)
        elif self.mode == kernel.LOCKED and self._locked_margin(self.y, clamp_load, temperature)[0] < 0:
            self.mode = kernel.SLIP_FWD if self._locked_margin(self.y, clamp_load, temperature)[1] > 0 \
                else kernel.SLIP_BWD
        while t_end - self.t > 1e-13:
            if self.mode in (kernel.SLIP_FWD, kernel.SLIP_BWD):
                sign = 1.0 if self.mode == kernel.SLIP_FWD else -1.0
                start_slip = sign * (self.y[n + i1] - self.y[n + i2])

                def event(t, y, *_):
                    return sign * (y[n + i1] - y[n + i2])
                # a mode entered at zero slip must first move away from zero
                event.terminal = start_slip > 0
                event.direction = -1
            elif self.mode == kernel.LOCKED:
                def event(t, y, *_):
                    return self._locked_margin(y, clamp_load, temperature)[0]
                event.terminal = True
                event.direction = -1
            else:
                event = None
            sol = solve_ivp(self._f, (self.t, t_end), self.y, method=self.method,
                            rtol=self.rtol, atol=self.atol, args=(clamp_load, temperature),
                            events=event)
            if sol.status == 1:
                self.t = float(sol.t_events[0][0])
                self.y = sol.y_events[0][0].copy()
                if self.mode == kernel.LOCKED:
                    need = self._locked_margin(self.y, clamp_load, temperature)[1]
                    self.mode = kernel.SLIP_FWD if need > 0 else kernel.SLIP_BWD
                else:
                    m1, m2 = self.model.mass[i1], self.model.mass[i2]
                    common = (m1 * self.y[n + i1] + m2 * self.y[n + i2]) / (m1 + m2)
                    self.y[n + i1] = self.y[n + i2] = common
                    self.mode = self._mode_at_zero_slip(clamp_load, temperature)
            else:
                self.t = float(t_end)
                self.y = sol.y[:, -1].copy()
        return self.y
