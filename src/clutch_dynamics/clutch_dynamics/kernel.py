"""Compiled core of the driveline model: right-hand side, Runge-Kutta step, stick-slip events.

Everything here is numba-compiled (cache=True) and works on flat arrays prepared by
simulator.py; no Python objects. The functions are compiled without numba's runtime
(_nrt=False): they never allocate (the caller owns every array), and without it numba's
reference counting of the eleven model arrays on every right-hand-side call costs more
than the physics (measured: 0.56 instead of 1.46 us per RK4 step). The state is always the full set of n coordinates
(angle q [rad], speed v [rad/s]) plus four cumulative energies [J]; while LOCKED the
clutch's driven coordinate gets exactly the driving one's acceleration, so the two
speeds stay bit-identical and the angle offset accumulated while slipping is kept.

Equations (Gkinis et al. 2019): generalised forces of the shafts from the energy
(Eqs. 1-9 slipping, 13-20 locked), engine torque T_e = T_m + sum T_pn sin(n w_p t + phi)
with w_p t = 2 theta_e (Eqs. 29-30, the firing phase follows the crank angle), road load
T_0 = R_w (F_r + F_d) + grade (Eqs. 26-28) split evenly over the road-load inertias, and
the clutch torque T_f = Z r_eff F_n mu(v, T) (Eq. 31).

Stick-slip (after Modelica.Mechanics.Rotational's friction state machine):
  SLIPPING_* -> LOCKED   when the slip speed crosses zero (located inside the step by
                         regula falsi on the step length) and the torque needed to stay
                         locked is within the static capacity; otherwise it continues
                         slipping the other way (a reversal).
  LOCKED -> SLIPPING_*   when the locked torque exceeds the static capacity (located
                         likewise); the kinetic torque then starts at the static value
                         (mu(0) is the static coefficient), so the torque is continuous.
  any -> OPEN            when the clamp load is zero; OPEN -> slipping/locked when it is not.
A slip mode only accepts a zero crossing after its slip was strictly non-zero in its own
direction (`armed`), so a mode entered at zero slip cannot switch back at once (no chatter);
but a slip that goes the other way before it ever grew (the torque to stay locked fell
back under the capacity within the step) is a return through zero, located likewise: the
friction torque never drives the slip it opposes.
"""
from collections import namedtuple

import numpy as np
from numba import njit

#: One driveline as flat arrays (simulator.compile_model): ip (int) and fp (float) are
#: indexed by I_* / F_*, mass [kg m^2] per coordinate, the shafts' coordinate pairs and
#: (ratio a, ratio b, k [N m/rad], c [N m s/rad]), the road-load coordinates and ratios, the
#: engine harmonics (amplitude [N m], phase [rad]), the lining table (temperatures [degC],
#: sliding speeds [m/s], mu), and u, the driver inputs held over a period (U_*).
Model = namedtuple('Model', 'ip fp mass shaft_idx shaft_par wheel_idx wheel_r harm temps '
                            'speeds mu u')
#: Scratch of rk_step and the event location: the tableau, stage derivatives of q, v and
#: the energies, three n-vectors (stage q, stage v, accelerations) and rhs()'s outputs.
Workspace = namedtuple('Workspace', 'a_tab b_tab kq ka kw vec out')
#: The integrator's state besides (q, v, w): a one-element record array.
STATE = np.dtype([('mode', np.int64), ('armed', np.int64), ('lock_events', np.int64),
                  ('unlock_events', np.int64), ('rk_steps', np.int64)])


def new_state():
    """The state record of a clutch that is open, with every count at zero."""
    state = np.zeros(1, dtype=STATE)
    state[0]['mode'] = OPEN
    return state

OPEN, SLIP_FWD, LOCKED, SLIP_BWD = 0, 1, 2, 3

# indices of the cumulative energies in `work` [J]
W_ENGINE, W_DAMPING, W_FRICTION, W_ROAD = 0, 1, 2, 3

# indices of `out` written by rhs()
O_FRICTION_TORQUE, O_ENGINE_TORQUE, O_ROAD_TORQUE, O_MU = 0, 1, 2, 3
O_P_ENGINE, O_P_DAMPING, O_P_FRICTION, O_P_ROAD = 4, 5, 6, 7
N_OUT = 8

# indices of the integer model array `ip`
I_N, I_ENGINE, I_DRIVING, I_DRIVEN = 0, 1, 2, 3
# indices of the float model array `fp`
F_TORQUE_PER_MU_N, F_SLIDING_RADIUS, F_FIRING, F_WHEEL_RADIUS = 0, 1, 2, 3
F_ROLLING_FORCE, F_GRADE_FORCE, F_DRAG_FACTOR, F_STANDSTILL, F_ENGINE_RATIO = 4, 5, 6, 7, 8
F_IDLE_SPEED, F_IDLE_GAIN, F_IDLE_MAX_TORQUE, F_MOTORING_TORQUE = 9, 10, 11, 12
F_FULL_LOAD_TORQUE, F_RATED_SPEED, F_CUTOFF_SPEED, F_BRAKE_STANDSTILL = 13, 14, 15, 16
N_FP = 17
# indices of the driver inputs `u`, held over a period like the
# clamp load: the engine torque demand [N m] and the service brake torque [N m]
U_ENGINE_DEMAND, U_BRAKE_TORQUE = 0, 1
N_U = 2

EVENT_ITERATIONS = 60


@njit(cache=True, _nrt=False, inline='always')
def _copy(dst, src):
    for i in range(src.size):
        dst[i] = src[i]


# |x| from which tanh(x) rounds to +-1.0 exactly in double precision (tests)
TANH_SATURATION = 19.1


@njit(cache=True, _nrt=False, inline='always')
def saturating_tanh(x):
    """np.tanh(x), not evaluated where it rounds to +-1.0 exactly (the same numbers)."""
    if x >= TANH_SATURATION:
        return 1.0
    if x <= -TANH_SATURATION:
        return -1.0
    return np.tanh(x)


@njit(cache=True, _nrt=False, inline='always')
def lining_mu(v, temperature, temps, speeds, mu):
    """mu [-] bilinear on the (temperature [degC], sliding speed [m/s]) grid, edge-held."""
    nt = temps.size
    if temperature <= temps[0]:
        i, wt = 0, 0.0
    elif temperature >= temps[nt - 1]:
        i, wt = nt - 1, 0.0
    else:
        i = np.searchsorted(temps, temperature) - 1
        wt = (temperature - temps[i]) / (temps[i + 1] - temps[i])
    ns = speeds.size
    if v >= speeds[ns - 1]:
        j, ws = ns - 2, 1.0
    else:
        j = np.searchsorted(speeds, v, side='right') - 1
        ws = (v - speeds[j]) / (speeds[j + 1] - speeds[j])
    lo = mu[i, j] + ws * (mu[i, j + 1] - mu[i, j])
    if wt == 0.0:
        return lo
    hi = mu[i + 1, j] + ws * (mu[i + 1, j + 1] - mu[i + 1, j])
    return lo + wt * (hi - lo)



@njit(cache=True, _nrt=False, inline='always')
def engine_mean_torque(crank_speed, demand, fp):
    """Mean crank torque T_m [N m] at crank speed [rad/s] for a torque demand [N m].

    The demand is limited to [-motoring torque, full-load torque at this speed] (the
    full-load curve is flat up to the rated speed and falls linearly to 0 at the cut-off
    speed: the governor's rev limit); the idle governor, a proportional speed controller
    around the idle speed with authority [-motoring torque, idle max torque], raises it
    when that is not enough to hold idle: T_m = max(limited demand, governor torque).
    A demand at or above the governor's maximum is used as it is below the rated speed
    (the paper's take-off: T_m = 250 N m exactly).
    """
    if crank_speed <= fp[F_RATED_SPEED]:
        full = fp[F_FULL_LOAD_TORQUE]
    elif crank_speed >= fp[F_CUTOFF_SPEED]:
        full = 0.0
    else:
        full = fp[F_FULL_LOAD_TORQUE] * (fp[F_CUTOFF_SPEED] - crank_speed) / (
            fp[F_CUTOFF_SPEED] - fp[F_RATED_SPEED])
    driver = min(max(demand, -fp[F_MOTORING_TORQUE]), full)
    governor = min(max(fp[F_IDLE_GAIN] * (fp[F_IDLE_SPEED] - crank_speed), -fp[F_MOTORING_TORQUE]),
                   fp[F_IDLE_MAX_TORQUE])
    return max(driver, governor)


@njit(cache=True, _nrt=False, inline='always')
def rhs(q, v, mode, clamp_load, temperature, model, a, out):
    """Accelerations a [rad/s^2] of all coordinates in `mode`; torques and powers in out.

    model: a Model, as built by simulator.compile_model().
    """
    ip, fp, mass, shaft_idx, shaft_par, wheel_idx, wheel_r, harm, temps, speeds, mu, u = model
    n = ip[I_N]
    for i in range(n):
        a[i] = 0.0
    # engine torque, Eqs. 29-30 (a[] holds generalised forces until the end); the mean
    # torque from the demand, the full-load curve and the idle governor
    ie = ip[I_ENGINE]
    re = fp[F_ENGINE_RATIO]
    crank = re * q[ie]
    te = engine_mean_torque(re * v[ie], u[U_ENGINE_DEMAND], fp)
    for k in range(harm.shape[0]):
        te += harm[k, 0] * np.sin((k + 1) * fp[F_FIRING] * crank + harm[k, 1])
    a[ie] += re * te
    p_engine = te * re * v[ie]
    # shafts: generalised forces from V and D (topology.py)
    p_damp = 0.0
    for s in range(shaft_idx.shape[0]):
        ia = shaft_idx[s, 0]
        ib = shaft_idx[s, 1]
        ra = shaft_par[s, 0]
        rb = shaft_par[s, 1]
        rel_v = ra * v[ia] - rb * v[ib]
        torque = shaft_par[s, 2] * (ra * q[ia] - rb * q[ib]) + shaft_par[s, 3] * rel_v
        a[ia] -= ra * torque
        a[ib] += rb * torque
        p_damp += shaft_par[s, 3] * rel_v * rel_v
    # road load, Eqs. 26-28: T_0 = R_w (F_r + F_d + F_grade), T_0 / n_wheels per wheel
    nw = wheel_idx.size
    t_road = 0.0
    p_road = 0.0
    if nw > 0:
        mean_w = 0.0
        for k in range(nw):
            mean_w += wheel_r[k] * v[wheel_idx[k]]
        mean_w /= nw
        speed = fp[F_WHEEL_RADIUS] * mean_w
        force = (fp[F_ROLLING_FORCE] * saturating_tanh(speed / fp[F_STANDSTILL])
                 + fp[F_DRAG_FACTOR] * speed * abs(speed) + fp[F_GRADE_FORCE])
        t_road = fp[F_WHEEL_RADIUS] * force
        # service brake: T_b / nw at each wheel against its rotation, regularised at
        # standstill like the rolling resistance (tanh of the wheel's speed over v_b);
        # its power is booked with the road load's
        t_brake = u[U_BRAKE_TORQUE] / nw
        for k in range(nw):
            a[wheel_idx[k]] -= wheel_r[k] * t_road / nw
            p_road += t_road / nw * wheel_r[k] * v[wheel_idx[k]]
            if t_brake != 0.0:
                w_k = wheel_r[k] * v[wheel_idx[k]]
                tb = t_brake * saturating_tanh(fp[F_WHEEL_RADIUS] * w_k / fp[F_BRAKE_STANDSTILL])
                a[wheel_idx[k]] -= wheel_r[k] * tb
                p_road += tb * w_k
    # clutch, Eq. 31
    i1 = ip[I_DRIVING]
    i2 = ip[I_DRIVEN]
    slip = v[i1] - v[i2]
    tf = 0.0
    mu_used = 0.0
    common = 0.0
    if mode == LOCKED:
        common = (a[i1] + a[i2]) / (mass[i1] + mass[i2])
        tf = mass[i2] * common - a[i2]          # torque the driving half puts on the disc
        mu_used = lining_mu(0.0, temperature, temps, speeds, mu)
    elif mode != OPEN:
        mu_used = lining_mu(abs(slip) * fp[F_SLIDING_RADIUS], temperature, temps, speeds, mu)
        tf = fp[F_TORQUE_PER_MU_N] * clamp_load * mu_used
        if mode == SLIP_BWD:
            tf = -tf
        a[i1] -= tf
        a[i2] += tf
    for i in range(n):
        a[i] /= mass[i]
    if mode == LOCKED:
        a[i1] = common          # identical, so the two speeds stay bit-identical
        a[i2] = common
    out[O_FRICTION_TORQUE] = tf
    out[O_ENGINE_TORQUE] = te
    out[O_ROAD_TORQUE] = t_road
    out[O_MU] = mu_used
    out[O_P_ENGINE] = p_engine
    out[O_P_DAMPING] = p_damp
    out[O_P_FRICTION] = tf * slip if mode != LOCKED else 0.0
    out[O_P_ROAD] = p_road


@njit(cache=True, _nrt=False)
def rk_step(q, v, w, h, mode, clamp_load, temperature, model, work, q_new, v_new, w_new):
    """One explicit Runge-Kutta step of length h [s] from (q, v, w) into (q_new, v_new, w_new).

    The method is the Butcher tableau (a, b) in work (methods.py): classical RK4 or the
    8th-order Dormand-Prince stages. w holds the cumulative energies [J], integrated with
    the same stages (quadrature states), so the energy books carry the method's order.
    """
    a_tab, b_tab, kq, ka, kw, vec, out = work
    n = q.size
    stages = b_tab.size
    qs, vs = vec[0], vec[1]
    for i in range(stages):
        for k in range(n):
            dq = 0.0
            dv = 0.0
            for j in range(i):
                c = a_tab[i, j]
                if c != 0.0:
                    dq += c * kq[j, k]
                    dv += c * ka[j, k]
            qs[k] = q[k] + h * dq
            vs[k] = v[k] + h * dv
            kq[i, k] = vs[k]
        rhs(qs, vs, mode, clamp_load, temperature, model, ka[i], out)
        for j in range(4):
            kw[i, j] = out[O_P_ENGINE + j]
    for k in range(n):
        dq = 0.0
        dv = 0.0
        for i in range(stages):
            dq += b_tab[i] * kq[i, k]
            dv += b_tab[i] * ka[i, k]
        q_new[k] = q[k] + h * dq
        v_new[k] = v[k] + h * dv
    for j in range(4):
        dw = 0.0
        for i in range(stages):
            dw += b_tab[i] * kw[i, j]
        w_new[j] = w[j] + h * dw


@njit(cache=True, _nrt=False)
def locked_torque(q, v, clamp_load, temperature, model, work):
    """Torque [N m] the clutch must transmit to keep its halves locked at (q, v)."""
    out = work.out
    rhs(q, v, LOCKED, clamp_load, temperature, model, work.vec[2], out)
    return out[O_FRICTION_TORQUE]


@njit(cache=True, _nrt=False)
def static_capacity(clamp_load, temperature, model):
    """Largest torque the clutch holds without slipping [N m]: Z r_eff mu(0, T) F_n."""
    return model.fp[F_TORQUE_PER_MU_N] * clamp_load * lining_mu(
        0.0, temperature, model.temps, model.speeds, model.mu)


@njit(cache=True, _nrt=False)
def _event_margin(kind, sign, q, v, clamp_load, temperature, model, work):
    """> 0 before the event, <= 0 at or past it.

    kind 0 (slipping): sign * slip speed; kind 1 (locked): capacity - |locked torque|.
    """
    ip = model.ip
    if kind == 0:
        return sign * (v[ip[I_DRIVING]] - v[ip[I_DRIVEN]])
    return (static_capacity(clamp_load, temperature, model)
            - abs(locked_torque(q, v, clamp_load, temperature, model, work)))


@njit(cache=True, _nrt=False)
def _locate_event(kind, sign, f0, f1, q, v, w, dt, mode, clamp_load, temperature, model, work,
                  qt, vt, wt):
    """Earliest step length tau in (0, dt] with margin <= 0 (Illinois regula falsi).

    On return (qt, vt, wt) is the state after a step of tau; returns (tau, steps used).
    """
    lo, hi, f_lo, f_hi = 0.0, dt, f0, f1
    side = 0
    steps = 0
    for _ in range(EVENT_ITERATIONS):
        # regula falsi; bisection when the secant leaves the bracket or is flat (a mode
        # entered at zero slip has f_lo = 0, and a trial can land on f = 0 exactly)
        tau = 0.5 * (lo + hi)
        if f_hi != f_lo:
            secant = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            if lo < secant < hi:
                tau = secant
        rk_step(q, v, w, tau, mode, clamp_load, temperature, model, work, qt, vt, wt)
        steps += 1
        f = _event_margin(kind, sign, qt, vt, clamp_load, temperature, model, work)
        if f > 0.0:
            lo, f_lo = tau, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = tau, f
            if side == 1:
                f_lo *= 0.5
            side = 1
        if hi - lo <= 1e-14 * dt:
            break
    if tau != hi:
        rk_step(q, v, w, hi, mode, clamp_load, temperature, model, work, qt, vt, wt)
        steps += 1
    return hi, steps


@njit(cache=True, _nrt=False)
def _mode_at_zero_slip(q, v, clamp_load, temperature, model, work):
    """At zero slip: LOCKED if the static capacity holds, else slip the way the torque pushes."""
    need = locked_torque(q, v, clamp_load, temperature, model, work)
    if abs(need) <= static_capacity(clamp_load, temperature, model):
        return LOCKED
    return SLIP_FWD if need > 0.0 else SLIP_BWD


@njit(cache=True, _nrt=False)
def _merge_halves(v, w, model):
    """Set both clutch halves to their momentum-weighted speed; the (round-off sized)
    kinetic energy this removes is booked as friction work, keeping the balance closed."""
    ip, mass = model.ip, model.mass
    i1 = ip[I_DRIVING]
    i2 = ip[I_DRIVEN]
    common = (mass[i1] * v[i1] + mass[i2] * v[i2]) / (mass[i1] + mass[i2])
    d = v[i1] - v[i2]
    w[W_FRICTION] += 0.5 * mass[i1] * mass[i2] / (mass[i1] + mass[i2]) * d * d
    v[i1] = common
    v[i2] = common


def make_workspace(n, tableau):
    """Tableau and scratch arrays for rk_step and the event location (once per simulator)."""
    a_tab, b_tab = tableau
    stages = b_tab.size
    return Workspace(np.ascontiguousarray(a_tab, dtype=float),
                     np.ascontiguousarray(b_tab, dtype=float), np.zeros((stages, n)),
                     np.zeros((stages, n)), np.zeros((stages, 4)), np.zeros((3, n)),
                     np.zeros(N_OUT))


@njit(cache=True, _nrt=False)
def enter_interval(q, v, state, clamp_load, temperature, model, work):
    """The mode at the start of an interval with a (new) clamp load held: OPEN at zero
    load, out of OPEN by the slip (or the static capacity at zero slip), and an unlock when
    the locked torque exceeds the capacity; updates armed and the unlock count, returns it."""
    st = state[0]
    ip = model.ip
    i1 = ip[I_DRIVING]
    i2 = ip[I_DRIVEN]
    mode = st.mode
    if clamp_load <= 0.0:
        mode = OPEN
        st.armed = 0
    elif mode == OPEN:
        slip = v[i1] - v[i2]
        if slip != 0.0:
            mode = SLIP_FWD if slip > 0.0 else SLIP_BWD
            st.armed = 1
        else:
            mode = _mode_at_zero_slip(q, v, clamp_load, temperature, model, work)
            st.armed = 0
    elif mode == LOCKED:
        if _event_margin(1, 1.0, q, v, clamp_load, temperature, model, work) <= 0.0:
            mode = SLIP_FWD if locked_torque(q, v, clamp_load, temperature, model, work) > 0.0 \
                else SLIP_BWD
            st.armed = 0
            st.unlock_events += 1
    return mode


@njit(cache=True, _nrt=False)
def advance(q, v, w, state, t0, t_end, h, clamp_load, temperature, model, work, buf, wbuf):
    """Integrate from t0 to t_end [s] with the inputs held; Runge-Kutta steps of at most h [s].

    q, v, w and the state record (STATE: mode, armed, lock and unlock events, Runge-Kutta
    steps) are updated in place. buf: shape (4, n) and wbuf: shape (2, 4) scratch for trial states.
    """
    st = state[0]
    ip = model.ip
    i1 = ip[I_DRIVING]
    i2 = ip[I_DRIVEN]
    q1, v1, qt, vt = buf[0], buf[1], buf[2], buf[3]
    w1, wt = wbuf[0], wbuf[1]
    mode = enter_interval(q, v, state, clamp_load, temperature, model, work)
    t = t0
    while t_end - t > 1e-12 * h:
        dt = min(h, t_end - t)
        rk_step(q, v, w, dt, mode, clamp_load, temperature, model, work, q1, v1, w1)
        st.rk_steps += 1
        kind = -1
        sign = 1.0
        if mode == SLIP_FWD or mode == SLIP_BWD:
            sign = 1.0 if mode == SLIP_FWD else -1.0
            f0 = sign * (v[i1] - v[i2])
            if f0 > 0.0:
                st.armed = 1
            f1 = sign * (v1[i1] - v1[i2])
            if st.armed == 1 and f1 <= 0.0:
                kind = 0
            elif st.armed == 0 and f1 < 0.0:
                # entered at zero slip (an unlock, a zero-slip start) and already the other
                # way at the step's end: the torque to stay locked fell back under the
                # capacity within the step, so the slip returned through zero and the
                # clutch sticks there (Modelica: forward sliding only while w_rel > 0)
                kind = 0
        elif mode == LOCKED:
            f1 = _event_margin(1, 1.0, q1, v1, clamp_load, temperature, model, work)
            if f1 <= 0.0:
                f0 = _event_margin(1, 1.0, q, v, clamp_load, temperature, model, work)
                kind = 1
        if kind < 0:
            _copy(q, q1)
            _copy(v, v1)
            _copy(w, w1)
            t += dt
            continue
        tau, used = _locate_event(kind, sign, f0, f1, q, v, w, dt, mode, clamp_load,
                                  temperature, model, work, qt, vt, wt)
        st.rk_steps += used
        _copy(q, qt)
        _copy(v, vt)
        _copy(w, wt)
        t += tau
        st.armed = 0
        if kind == 0:
            _merge_halves(v, w, model)
            mode = _mode_at_zero_slip(q, v, clamp_load, temperature, model, work)
            if mode == LOCKED:
                st.lock_events += 1
        else:
            mode = SLIP_FWD if locked_torque(q, v, clamp_load, temperature, model, work) > 0.0 \
                else SLIP_BWD
            st.unlock_events += 1
    st.mode = mode


# layout of one record row (record_row); per-coordinate blocks follow the scalars
R_T, R_MODE, R_CLAMP, R_TEMPERATURE, R_ENGINE_TORQUE, R_ROAD_TORQUE = 0, 1, 2, 3, 4, 5
R_FRICTION_TORQUE, R_MU, R_FRICTION_POWER, R_W_ENGINE, R_W_DAMPING, R_W_FRICTION = 6, 7, 8, 9, 10, 11
R_W_ROAD, R_KINETIC, R_POTENTIAL, R_VEHICLE_SPEED = 12, 13, 14, 15
R_SCALARS = 16


def record_width(n):
    """Length of a record row for n coordinates: scalars, then angle, omega, alpha."""
    return R_SCALARS + 3 * n


@njit(cache=True, _nrt=False)
def record_row(t, q, v, w, state, clamp_load, temperature, model, work, row):
    """Write the observable state at time t into row (layout R_*; shape record_width(n))."""
    fp, mass, shaft_idx, shaft_par = model.fp, model.mass, model.shaft_idx, model.shaft_par
    wheel_idx, wheel_r = model.wheel_idx, model.wheel_r
    n = q.size
    out = work.out
    a = work.vec[2]
    mode = state[0].mode
    rhs(q, v, mode, clamp_load, temperature, model, a, out)
    kinetic = 0.0
    for i in range(n):
        kinetic += 0.5 * mass[i] * v[i] * v[i]
        row[R_SCALARS + i] = q[i]
        row[R_SCALARS + n + i] = v[i]
        row[R_SCALARS + 2 * n + i] = a[i]
    potential = 0.0
    for s in range(shaft_idx.shape[0]):
        d = shaft_par[s, 0] * q[shaft_idx[s, 0]] - shaft_par[s, 1] * q[shaft_idx[s, 1]]
        potential += 0.5 * shaft_par[s, 2] * d * d
    speed = 0.0
    nw = wheel_idx.size
    for k in range(nw):
        speed += wheel_r[k] * v[wheel_idx[k]] / nw
    row[R_T] = t
    row[R_MODE] = mode
    row[R_CLAMP] = clamp_load
    row[R_TEMPERATURE] = temperature
    row[R_ENGINE_TORQUE] = out[O_ENGINE_TORQUE]
    row[R_ROAD_TORQUE] = out[O_ROAD_TORQUE]
    row[R_FRICTION_TORQUE] = out[O_FRICTION_TORQUE]
    row[R_MU] = out[O_MU]
    row[R_FRICTION_POWER] = out[O_P_FRICTION]
    row[R_W_ENGINE] = w[W_ENGINE]
    row[R_W_DAMPING] = w[W_DAMPING]
    row[R_W_FRICTION] = w[W_FRICTION]
    row[R_W_ROAD] = w[W_ROAD]
    row[R_KINETIC] = kinetic
    row[R_POTENTIAL] = potential
    row[R_VEHICLE_SPEED] = speed * fp[F_WHEEL_RADIUS]


@njit(cache=True, _nrt=False)
def all_finite(row):
    """True when every number of a record row is finite (the divergence guard)."""
    for i in range(row.size):
        if not np.isfinite(row[i]):
            return False
    return True


@njit(cache=True, _nrt=False)
def advance_record(q, v, w, state, t0, t_end, h, clamp_load, temperature, demand, brake,
                   model, work, buf, wbuf, row):
    """One period in one call: the driver inputs (demand, brake) into model.u, advance() to
    t_end, and row = record_row at t_end; returns whether every number of row is finite.
    The same arithmetic as those steps one by one (and as run_periods for one period)."""
    model.u[U_ENGINE_DEMAND] = demand
    model.u[U_BRAKE_TORQUE] = brake
    advance(q, v, w, state, t0, t_end, h, clamp_load, temperature, model, work, buf, wbuf)
    record_row(t_end, q, v, w, state, clamp_load, temperature, model, work, row)
    return all_finite(row)


@njit(cache=True, _nrt=False)
def run_periods(q, v, w, state, t0, t_ends, h, clamp_loads, temperatures, demands, brakes,
                model, work, buf, wbuf, records):
    """Advance period after period from t0 to each t_ends[k] [s] with clamp_loads[k],
    temperatures[k] and the driver inputs demands[k], brakes[k] (into model.u) held;
    records[k] = record_row at t_ends[k]. The same arithmetic as setting model.u and
    calling advance() and record_row() once per period."""
    t_start = t0
    for k in range(t_ends.size):
        model.u[U_ENGINE_DEMAND] = demands[k]
        model.u[U_BRAKE_TORQUE] = brakes[k]
        advance(q, v, w, state, t_start, t_ends[k], h, clamp_loads[k], temperatures[k], model,
                work, buf, wbuf)
        record_row(t_ends[k], q, v, w, state, clamp_loads[k], temperatures[k], model, work,
                   records[k])
        t_start = t_ends[k]
