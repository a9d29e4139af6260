"""Exponential Gauss collocation for the driveline, with the kernel's events and energy books:
the method of study_exponential_collocation.py (a study, not a kernel method).

The springs and dampers are linear, so with y = (q, v) the model is y' = A y + N(y): A holds
the shafts (the generalised forces of V and D, as kernel.rhs computes them), N the engine
torque (Eqs. 29-30), the clutch friction (Eq. 31) and the road load and brake (Eqs. 26-28),
which act on a handful of coordinates only (the engine's, the clutch halves, the road-load
inertias: the *forced* coordinates) and read a handful of state components (the crank angle
and the speeds of those coordinates: the *inputs*). A step of length h takes A exactly and
N through its interpolation polynomial on s Gauss nodes c_i (Hochbruck & Ostermann 2010,
exponential collocation):

    Y(c h) = e^(c h A) y0 + h sum_j W_j(c) N_j,   W_j(c) = int_0^c e^((c - r) h A) l_j(r) dr

(l_j the Lagrange basis on the nodes). With l_j(r) = sum_k L_jk r^k the integral is
sum_k L_jk c^(k+1) k! phi_(k+1)(c h A), and the phi-functions come from one matrix
exponential of an augmented matrix (scipy.linalg.expm) per node. So the overdamped modes
that bound dop853 to 220 us (about -2.9e4 1/s) bound nothing here. While the clutch is
LOCKED its halves share one acceleration (kernel.rhs's `common`), so A and N differ by
mode: one set of matrices for OPEN and the slip modes, one for LOCKED.

The compiled part (advance, run_periods: kernel.advance's and kernel.run_periods'
contracts) advances each interval that is a whole number of steps of h by collocation steps
in the clutch mode of the interval's start (kernel.enter_interval). The node values of N
come from fixed-point sweeps started from the previous step's node polynomial extrapolated
to the new nodes (its friction part scaled by the new clamp load), or from N at the step's
start when there is no previous step in this mode. The energy books are the Gauss quadrature
of the powers at the nodes (the shafts' damping power from their relative speeds there).
The kernel's dop853 (kernel.advance, h / FALLBACK_SUBSTEPS steps) takes over where the
mode changes: an interval whose start changes the mode (its input jump sets the overdamped
modes ringing, which N's polynomial cannot follow), and a step in which the slip reaches
zero at a node or at its end (slipping) or the torque to stay locked reaches the static
capacity (locked), which it locates; so do intervals that are not a whole number of steps.
While LOCKED the two halves get the same speed and angle increment after each step.
Compiled like kernel.py: numba without its runtime, no allocation (Scratch).
"""

from collections import namedtuple
from math import factorial

import numpy as np
from numba import njit
from numpy.polynomial import legendre
from scipy.linalg import expm

from clutch_dynamics import kernel
from clutch_dynamics.topology import assemble
from clutch_dynamics.kernel import (F_BRAKE_STANDSTILL, F_DRAG_FACTOR, F_ENGINE_RATIO, F_FIRING,
                                    F_GRADE_FORCE, F_ROLLING_FORCE, F_SLIDING_RADIUS,
                                    F_STANDSTILL, F_TORQUE_PER_MU_N, F_WHEEL_RADIUS, I_DRIVEN,
                                    I_DRIVING, LOCKED, OPEN, SLIP_BWD, SLIP_FWD,
                                    U_BRAKE_TORQUE, U_ENGINE_DEMAND)


#: The matrices of one clutch mode for a step of h [s], restricted to the rows the kernel
#: forms and the columns N writes (h folded into the W's):
#:   e_nodes (s, n_in, 2n), w_nodes (s, s, n_in, n_out): N's inputs at node i from y0 and N_j;
#:   e_check (s, n_check, 2n), w_check (s, s, n_check, n_out): the check rows at node i
#:     (the linear part of the locked torque, then each shaft's relative speed);
#:   e_end (2n, 2n), w_end (s, 2n, n_out): the state after the step.
ModeMatrices = namedtuple('ModeMatrices', 'e_nodes w_nodes e_check w_check e_end w_end')

#: The method for one driveline and step: h [s]; the fixed-point sweeps per step from the
#: predictor; the Gauss weights on [0, 1] (quadrature
#: of the energy books) and the extrapolation of a step's node polynomial to the next
#: step's nodes (the predictor); index arrays: `inputs` (into y: crank angle, then the
#: speeds of the engine's coordinate, the driving and driven halves and each road-load
#: coordinate), `forced` (the coordinates N writes, once each), and the position in
#: `forced` of the engine's, the two halves' and each road-load coordinate; `free` (OPEN
#: and slipping) and `locked` ModeMatrices.
Method = namedtuple('Method', 'h sweeps weights extrapolate inputs forced out_engine out_driving '
                              'out_driven out_wheels free locked')


def linear_part(sim, locked):
    """A (2n x 2n) of a DrivelineSimulator: the shafts' springs and dampers (topology.assemble,
    with the damping the kernel uses); locked: the clutch halves share their acceleration
    (the sum of their forces over their inertias)."""
    model, n = sim.model, len(sim.names)
    matrices = assemble(sim.topology, shaft_damping=model.shaft_par[:, 3])
    force = -np.hstack([matrices.stiffness, matrices.damping])   # generalised forces from y
    acceleration = force / model.mass[:, None]
    if locked:
        i1, i2 = model.ip[kernel.I_DRIVING], model.ip[kernel.I_DRIVEN]
        acceleration[[i1, i2]] = (force[i1] + force[i2]) / (model.mass[i1] + model.mass[i2])
    return np.vstack([np.hstack([np.zeros((n, n)), np.eye(n)]), acceleration])


def check_rows(sim):
    """(n_check, 2n): the linear part of the torque that keeps the halves locked,
    (m2 F1 - m1 F2) / (m1 + m2) with F the shafts' forces on them, then each shaft's
    relative speed ra va - rb vb (its damping power is c times its square)."""
    model, n = sim.model, len(sim.names)
    a_free = linear_part(sim, locked=False)
    i1, i2 = model.ip[kernel.I_DRIVING], model.ip[kernel.I_DRIVEN]
    m1, m2 = model.mass[i1], model.mass[i2]
    locked = (m2 * m1 * a_free[n + i1] - m1 * m2 * a_free[n + i2]) / (m1 + m2)
    relative = np.zeros((len(model.shaft_idx), 2 * n))
    for s, ((ia, ib), (ra, rb, _, _)) in enumerate(zip(model.shaft_idx, model.shaft_par)):
        relative[s, n + ia] += ra
        relative[s, n + ib] -= rb
    return np.vstack([locked, relative])


def phi_functions(z, count):
    """[e^z, phi_1(z), ..., phi_count(z)] from the top block row of one expm."""
    d = z.shape[0]
    big = np.zeros((d * (count + 1), d * (count + 1)))
    big[:d, :d] = z
    for k in range(count):
        big[d * k:d * (k + 1), d * (k + 1):d * (k + 2)] = np.eye(d)
    top = expm(big)[:d]
    return [top[:, d * k:d * (k + 1)] for k in range(count + 1)]


def gauss_nodes(s):
    """The s Gauss-Legendre nodes and weights on [0, 1]."""
    nodes, weights = legendre.leggauss(s)
    return (nodes + 1.0) / 2.0, weights / 2.0


def mode_matrices(a_matrix, h, nodes, lagrange, inputs, outputs, checks):
    """ModeMatrices of y' = a_matrix y + N for steps of h [s] on the Gauss nodes, whose
    Lagrange basis is l_j(r) = sum_k lagrange[j, k] r^k; outputs: the components of y that N
    writes (the forced coordinates' accelerations)."""
    s = nodes.size
    exponentials, weights = [], []
    for c in (*nodes, 1.0):
        phis = phi_functions(c * h * a_matrix, s)
        # int_0^c e^((c - r) h A) r^k dr = c^(k+1) k! phi_(k+1)(c h A)
        monomials = [c ** (k + 1) * factorial(k) * phis[k + 1] for k in range(s)]
        exponentials.append(phis[0])
        weights.append([h * sum(lagrange[j, k] * monomials[k] for k in range(s))[:, outputs]
                        for j in range(s)])
    node_e, node_w = np.array(exponentials[:s]), np.array(weights[:s])    # (s, 2n, 2n), (s, s, 2n, n_out)
    return ModeMatrices(
        e_nodes=np.ascontiguousarray(node_e[:, inputs]),
        w_nodes=np.ascontiguousarray(node_w[:, :, inputs]),
        e_check=np.ascontiguousarray(np.einsum('rc,icd->ird', checks, node_e)),
        w_check=np.ascontiguousarray(np.einsum('rc,ijcd->ijrd', checks, node_w)),
        e_end=np.ascontiguousarray(exponentials[s]), w_end=np.ascontiguousarray(weights[s]))


def build(sim, h, s, sweeps):
    """The Method for steps of h [s] on s Gauss nodes with `sweeps` fixed-point sweeps from
    the predictor, on a DrivelineSimulator's model."""
    model, n = sim.model, len(sim.names)
    ie, i1, i2 = (int(model.ip[i]) for i in (kernel.I_ENGINE, kernel.I_DRIVING, kernel.I_DRIVEN))
    wheels = [int(i) for i in model.wheel_idx]
    forced = sorted({ie, i1, i2, *wheels})
    position = {c: k for k, c in enumerate(forced)}
    inputs = np.array([ie, n + ie, n + i1, n + i2, *(n + w for w in wheels)], dtype=np.int64)
    outputs = [n + c for c in forced]
    nodes, weights = gauss_nodes(s)
    lagrange = np.linalg.inv(np.vander(nodes, s, increasing=True)).T
    # the polynomial through a step's nodes, evaluated at the next step's nodes 1 + c_i
    extrapolate = np.array([[sum(lagrange[j, k] * (1.0 + c) ** k for k in range(s))
                             for j in range(s)] for c in nodes])
    checks = check_rows(sim)
    matrices = {locked: mode_matrices(linear_part(sim, locked), h, nodes, lagrange, inputs,
                                      outputs, checks)
                for locked in (False, True)}
    return Method(float(h), int(sweeps), weights, extrapolate, inputs, np.array(forced, dtype=np.int64),
                  position[ie], position[i1], position[i2],
                  np.array([position[w] for w in wheels], dtype=np.int64),
                  matrices[False], matrices[True])


#: fixed-point sweeps from N at a step's start (6 reach the converged values while slipping)
COLD_SWEEPS = 6
#: dop853 steps per collocation step where an event is located
FALLBACK_SUBSTEPS = 6

# per node, besides N's accelerations (Scratch.extra): powers [W] and the locked torque's
# part from N [N m]
E_ENGINE, E_FRICTION, E_ROAD, E_LOCKED = 0, 1, 2, 3
N_EXTRA = 4
# Scratch.info: a predictor is available (1.0) for this mode, at this clamp load [N]
H_VALID, H_MODE, H_LOAD = 0, 1, 2

#: Scratch of the steps: node values of N (now, new), the sweeps' fixed part and inputs,
#: the check rows and extras per node, the state y = (q, v) before and after a step, the
#: energies after it, and the predictor's info (H_*).
Scratch = namedtuple('Scratch', 'n_now n_new base x checks extra y y_new w_new info')


def make_scratch(method, n):
    """Scratch for the method on n coordinates, with no predictor yet."""
    s, n_in = method.free.e_nodes.shape[:2]
    n_out, n_check = method.forced.size, method.free.e_check.shape[1]
    return Scratch(np.zeros((s, n_out)), np.zeros((s, n_out)), np.zeros((s, n_in)),
                   np.zeros((s, n_in)), np.zeros((s, n_check)), np.zeros((s, N_EXTRA)),
                   np.zeros(2 * n), np.zeros(2 * n), np.zeros(4), np.zeros(3))


@njit(cache=True, _nrt=False)
def nonlinear(x, mode, clamp_load, temperature, model, method, acc, extra):
    """N: the accelerations [rad/s^2] of the forced coordinates (method.forced) from the
    engine torque (Eqs. 29-30), the road load and brake (Eqs. 26-28) and the friction
    (Eq. 31), at inputs x (crank-side angle, then the speeds of method.inputs); kernel.rhs's
    terms. extra: the engine, friction and road powers [W] and, LOCKED, N's part of the
    torque that keeps the halves locked [N m]."""
    fp, mass, harm, u = model.fp, model.mass, model.harm, model.u
    forced = method.forced
    for o in range(forced.size):
        acc[o] = 0.0                     # generalised forces until the end
    re = fp[F_ENGINE_RATIO]
    te = kernel.engine_mean_torque(re * x[1], u[U_ENGINE_DEMAND], fp)
    for k in range(harm.shape[0]):
        te += harm[k, 0] * np.sin((k + 1) * fp[F_FIRING] * re * x[0] + harm[k, 1])
    acc[method.out_engine] += re * te
    extra[E_ENGINE] = te * re * x[1]
    wheels = method.out_wheels
    nw = wheels.size
    p_road = 0.0
    if nw > 0:
        wheel_r = model.wheel_r
        mean_w = 0.0
        for k in range(nw):
            mean_w += wheel_r[k] * x[4 + k]
        mean_w /= nw
        speed = fp[F_WHEEL_RADIUS] * mean_w
        force = (fp[F_ROLLING_FORCE] * kernel.saturating_tanh(speed / fp[F_STANDSTILL])
                 + fp[F_DRAG_FACTOR] * speed * abs(speed) + fp[F_GRADE_FORCE])
        t_road = fp[F_WHEEL_RADIUS] * force
        t_brake = u[U_BRAKE_TORQUE] / nw
        for k in range(nw):
            acc[wheels[k]] -= wheel_r[k] * t_road / nw
            p_road += t_road / nw * wheel_r[k] * x[4 + k]
            if t_brake != 0.0:
                w_k = wheel_r[k] * x[4 + k]
                tb = t_brake * kernel.saturating_tanh(fp[F_WHEEL_RADIUS] * w_k / fp[F_BRAKE_STANDSTILL])
                acc[wheels[k]] -= wheel_r[k] * tb
                p_road += tb * w_k
    extra[E_ROAD] = p_road
    o1, o2 = method.out_driving, method.out_driven
    m1, m2 = mass[model.ip[I_DRIVING]], mass[model.ip[I_DRIVEN]]
    extra[E_FRICTION] = 0.0
    extra[E_LOCKED] = 0.0
    common = 0.0
    if mode == LOCKED:
        extra[E_LOCKED] = (m2 * acc[o1] - m1 * acc[o2]) / (m1 + m2)
        common = (acc[o1] + acc[o2]) / (m1 + m2)
    elif mode != OPEN:
        slip = x[2] - x[3]
        tf = fp[F_TORQUE_PER_MU_N] * clamp_load * kernel.lining_mu(
            abs(slip) * fp[F_SLIDING_RADIUS], temperature, model.temps, model.speeds, model.mu)
        if mode == SLIP_BWD:
            tf = -tf
        acc[o1] -= tf
        acc[o2] += tf
        extra[E_FRICTION] = tf * slip
    for o in range(forced.size):
        acc[o] /= mass[forced[o]]
    if mode == LOCKED:
        acc[o1] = common
        acc[o2] = common


@njit(cache=True, _nrt=False)
def _sweep_inputs(m, i, base, n_now, x):
    """x = the inputs of N at node i: e^(c_i h A) y0 (base) + h sum_j W_j(c_i) N_j."""
    w_nodes = m.w_nodes
    s, n_out = n_now.shape
    for r in range(x.size):
        acc = base[i, r]
        for j in range(s):
            for c in range(n_out):
                acc += w_nodes[i, j, r, c] * n_now[j, c]
        x[r] = acc


@njit(cache=True, _nrt=False)
def collocation_step(mode, armed, warm, scale, clamp_load, temperature, model, method, m, work,
                     sc):
    """One step of method.h from sc.y into sc.y_new, adding its energies to sc.w_new (the
    energies at the step's start on entry). m: the mode's ModeMatrices; armed: the slip
    mode's kernel.STATE armed; warm: start from the predictor (sc.n_now holds the previous
    step's node values), its friction part times scale. Returns True when the mode would
    change inside the step (then sc.y_new and sc.w_new are not to be used)."""
    e_nodes, e_end, w_end = m.e_nodes, m.e_end, m.w_end
    n_now, n_new, base, xs, extra = sc.n_now, sc.n_new, sc.base, sc.x, sc.extra
    y, y_new = sc.y, sc.y_new
    s, n_out = n_now.shape
    n_in, d = base.shape[1], y.size
    for i in range(s):
        for r in range(n_in):
            acc = 0.0
            for c in range(d):
                acc += e_nodes[i, r, c] * y[c]
            base[i, r] = acc
    o1, o2 = method.out_driving, method.out_driven
    if warm:
        ex = method.extrapolate
        for i in range(s):
            for c in range(n_out):
                acc = 0.0
                for j in range(s):
                    acc += ex[i, j] * n_now[j, c]
                n_new[i, c] = acc * scale if c == o1 or c == o2 else acc
        sweeps = method.sweeps
    else:
        for r in range(n_in):
            xs[0, r] = y[method.inputs[r]]
        nonlinear(xs[0], mode, clamp_load, temperature, model, method, n_new[0], extra[0])
        for i in range(1, s):
            for c in range(n_out):
                n_new[i, c] = n_new[0, c]
        sweeps = COLD_SWEEPS
    for i in range(s):
        for c in range(n_out):
            n_now[i, c] = n_new[i, c]
    for _ in range(sweeps):
        for i in range(s):
            _sweep_inputs(m, i, base, n_now, xs[i])
            nonlinear(xs[i], mode, clamp_load, temperature, model, method, n_new[i], extra[i])
        for i in range(s):
            for c in range(n_out):
                n_now[i, c] = n_new[i, c]
    for r in range(d):
        acc = 0.0
        for c in range(d):
            acc += e_end[r, c] * y[c]
        for j in range(s):
            for c in range(n_out):
                acc += w_end[j, r, c] * n_now[j, c]
        y_new[r] = acc
    # the check rows at the nodes: the linear part of the locked torque, the shafts' speeds
    e_check, w_check, checks = m.e_check, m.w_check, sc.checks
    for i in range(s):
        for r in range(checks.shape[1]):
            acc = 0.0
            for c in range(d):
                acc += e_check[i, r, c] * y[c]
            for j in range(s):
                for c in range(n_out):
                    acc += w_check[i, j, r, c] * n_now[j, c]
            checks[i, r] = acc
    # events at the nodes and the step's end (kernel.advance's tests)
    n = d // 2
    i1, i2 = model.ip[I_DRIVING], model.ip[I_DRIVEN]
    if mode == SLIP_FWD or mode == SLIP_BWD:
        sign = 1.0 if mode == SLIP_FWD else -1.0
        for i in range(s + 1):
            f = sign * (xs[i, 2] - xs[i, 3]) if i < s else sign * (y_new[n + i1] - y_new[n + i2])
            if f < 0.0 or (armed == 1 and f == 0.0):
                return True
    elif mode == LOCKED:
        y_new[n + i2] = y_new[n + i1]           # one rigid body: one speed, the offset kept
        y_new[i2] = y[i2] + (y_new[i1] - y[i1])
        capacity = kernel.static_capacity(clamp_load, temperature, model)
        for i in range(s):
            if capacity - abs(checks[i, 0] + extra[i, E_LOCKED]) <= 0.0:
                return True
        if capacity - abs(kernel.locked_torque(y_new[:n], y_new[n:], clamp_load, temperature,
                                               model, work)) <= 0.0:
            return True
    # the energy books: Gauss quadrature of the powers at the nodes
    shaft_par, weights, h = model.shaft_par, method.weights, method.h
    p_engine = p_damping = p_friction = p_road = 0.0
    for i in range(s):
        damping = 0.0
        for k in range(shaft_par.shape[0]):
            damping += shaft_par[k, 3] * checks[i, 1 + k] * checks[i, 1 + k]
        p_engine += weights[i] * extra[i, E_ENGINE]
        p_damping += weights[i] * damping
        p_friction += weights[i] * extra[i, E_FRICTION]
        p_road += weights[i] * extra[i, E_ROAD]
    w_new = sc.w_new
    w_new[kernel.W_ENGINE] += h * p_engine
    w_new[kernel.W_DAMPING] += h * p_damping
    w_new[kernel.W_FRICTION] += h * p_friction
    w_new[kernel.W_ROAD] += h * p_road
    return False


@njit(cache=True, _nrt=False)
def advance(q, v, w, state, t0, t_end, clamp_load, temperature, model, work, buf, wbuf, method, sc):
    """kernel.advance's contract (q, v, w and the state record updated in place) with
    collocation steps of method.h; see the module's doc for where dop853 takes over."""
    h = method.h
    fallback_h = h / FALLBACK_SUBSTEPS
    steps = int(round((t_end - t0) / h))
    info = sc.info
    st = state[0]
    collocate = steps >= 1 and abs(t0 + steps * h - t_end) <= 1e-9 * h
    if collocate:
        mode = kernel.enter_interval(q, v, state, clamp_load, temperature, model, work)
        # a mode just entered (the clutch closed, opened or unlocked): the step's input jump
        # sets the overdamped modes ringing through N, which its polynomial cannot follow
        collocate = mode == st.mode
        st.mode = mode
    if not collocate:
        kernel.advance(q, v, w, state, t0, t_end, fallback_h, clamp_load, temperature, model,
                       work, buf, wbuf)
        info[H_VALID] = 0.0
        return
    n = q.size
    i1, i2 = model.ip[I_DRIVING], model.ip[I_DRIVEN]
    y, y_new, w_new = sc.y, sc.y_new, sc.w_new
    for k in range(steps):
        t = t0 + k * h
        mode = st.mode
        slipping = mode == SLIP_FWD or mode == SLIP_BWD
        if slipping and (1.0 if mode == SLIP_FWD else -1.0) * (v[i1] - v[i2]) > 0.0:
            st.armed = 1
        warm = info[H_VALID] == 1.0 and info[H_MODE] == mode
        scale = clamp_load / info[H_LOAD] if warm and slipping else 1.0
        for i in range(n):
            y[i] = q[i]
            y[n + i] = v[i]
        for j in range(4):
            w_new[j] = w[j]
        m = method.locked if mode == LOCKED else method.free
        if collocation_step(mode, st.armed, warm, scale, clamp_load, temperature, model, method,
                            m, work, sc):
            kernel.advance(q, v, w, state, t, t + h, fallback_h, clamp_load, temperature, model,
                           work, buf, wbuf)
            info[H_VALID] = 0.0
            continue
        for i in range(n):
            q[i] = y_new[i]
            v[i] = y_new[n + i]
        for j in range(4):
            w[j] = w_new[j]
        info[H_VALID] = 1.0
        info[H_MODE] = mode
        info[H_LOAD] = clamp_load


@njit(cache=True, _nrt=False)
def run_periods(q, v, w, state, t0, t_ends, clamp_loads, temperatures, demands, brakes,
                model, work, buf, wbuf, records, method, sc):
    """kernel.run_periods with the collocation advance(): the same numbers as setting
    model.u and calling advance() and kernel.record_row() once per period."""
    t_start = t0
    for k in range(t_ends.size):
        model.u[U_ENGINE_DEMAND] = demands[k]
        model.u[U_BRAKE_TORQUE] = brakes[k]
        advance(q, v, w, state, t_start, t_ends[k], clamp_loads[k], temperatures[k], model,
                work, buf, wbuf, method, sc)
        kernel.record_row(t_ends[k], q, v, w, state, clamp_loads[k], temperatures[k], model,
                          work, records[k])
        t_start = t_ends[k]
