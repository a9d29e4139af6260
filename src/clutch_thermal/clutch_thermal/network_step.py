"""The thermal network's period step, compiled: one call advances the three bodies of
clutch_thermal.network over one period (numba, flat arrays, no Python objects, no rclpy).

    code = advance(state, coefficients, t_end_s, friction_work_J, flywheel_speed_rad_s,
                   disc_speed_rad_s)

ThermalNetwork.advance (the thermal node: one call per contact) and the compiled coupled
loop of clutch_bringup both call this function, so the Python path and the compiled path
run one definition of the step. Its ``py_func`` is the same arithmetic in CPython; the
tests compare the two bit for bit (no fastmath: the operations keep their order, and the
powers of the convection correlations are libm's pow in both).

state (float64, shape (N_STATE,), S_*): time [s], friction work consumed [J], the disc,
flywheel and pressure plate temperatures [degC], and the cumulative heat generated,
stored, convected and conducted out [J] since the start.
coefficients (float64, shape (N_COEFFICIENTS,), C_*): what ThermalNetwork derives from
its parameters once (heat capacities, conductances, the lining's heat share, the air and
environment temperatures, the exposed areas and the radii of the convection correlations).
"""
import math

from numba import njit

from clutch_thermal.convection import rotating_cylinder_coefficient, rotating_disc_coefficient

# state indices
S_T, S_WORK, S_DISC, S_FLYWHEEL, S_PRESSURE_PLATE = 0, 1, 2, 3, 4
S_GENERATED, S_STORED, S_CONVECTED, S_CONDUCTED_OUT = 5, 6, 7, 8
N_STATE = 9

# coefficient indices: heat capacities m c [J/K] (Eq. 32)
C_CAPACITY_DISC, C_CAPACITY_FLYWHEEL, C_CAPACITY_PRESSURE_PLATE = 0, 1, 2
# conductances [W/K]: lining <-> flywheel / pressure plate, flywheel -> crankshaft,
# pressure plate -> cover; the lining's share of the interface heat [-]
C_G_DISC_FLYWHEEL, C_G_DISC_PRESSURE_PLATE, C_G_CRANKSHAFT, C_G_COVER, C_LINING_SHARE = 3, 4, 5, 6, 7
# temperatures [degC]: air, engine compartment, initial (the zero of the heat stored)
C_T_AIR, C_T_ENGINE, C_T_INITIAL = 8, 9, 10
# air: kinematic viscosity [m^2/s], conductivity [W/(m K)], Pr^(1/3); natural and fixed
# convection coefficients [W/(m^2 K)] (fixed: NaN = none)
C_AIR_VISCOSITY, C_AIR_CONDUCTIVITY, C_PRANDTL_CBRT, C_NATURAL, C_FIXED = 11, 12, 13, 14, 15
# rotating discs (faces), radius r [m] and r^2: flywheel, pressure plate
C_FLYWHEEL_R, C_FLYWHEEL_R2, C_PP_R, C_PP_R2 = 16, 17, 18, 19
# rotating cylinders (rims), diameter D [m] and D^2: lining inner / outer, flywheel outer,
# pressure plate inner / outer
C_LINING_INNER_D, C_LINING_INNER_D2, C_LINING_OUTER_D, C_LINING_OUTER_D2 = 20, 21, 22, 23
C_FLYWHEEL_D, C_FLYWHEEL_D2, C_PP_INNER_D, C_PP_INNER_D2, C_PP_OUTER_D, C_PP_OUTER_D2 = 24, 25, 26, 27, 28, 29
# exposed areas [m^2]: disc rims, flywheel engine face, uncovered clutch-side face and rim,
# pressure plate face and rims
C_A_DISC_INNER_RIM, C_A_DISC_OUTER_RIM, C_A_FLYWHEEL_ENGINE_FACE = 30, 31, 32
C_A_FLYWHEEL_UNCOVERED_FACE, C_A_FLYWHEEL_RIM = 33, 34
C_A_PP_FACE, C_A_PP_INNER_RIM, C_A_PP_OUTER_RIM = 35, 36, 37
N_COEFFICIENTS = 38

# return codes of advance (ThermalNetwork turns them into its ValueError messages)
OK, BAD_TIME, BAD_WORK, BAD_SPEED = 0, 1, 2, 3


@njit(cache=True, _nrt=False)
def _disc_face(omega, c, radius, radius_sq):
    return rotating_disc_coefficient(omega, c[radius], c[radius_sq], c[C_AIR_VISCOSITY],
                                     c[C_AIR_CONDUCTIVITY], c[C_NATURAL], c[C_FIXED])


@njit(cache=True, _nrt=False)
def _rim(omega, c, diameter, diameter_sq):
    return rotating_cylinder_coefficient(omega, c[diameter], c[diameter_sq], c[C_AIR_VISCOSITY],
                                         c[C_AIR_CONDUCTIVITY], c[C_PRANDTL_CBRT], c[C_NATURAL],
                                         c[C_FIXED])


@njit(cache=True, _nrt=False)
def convection_conductances(c, flywheel_speed_rad_s, disc_speed_rad_s):
    """(disc->air, flywheel->air, flywheel->engine compartment, pressure plate->air) h A
    [W/K]: the disc rims turn with the disc, flywheel and pressure plate with the flywheel."""
    w_f, w_d = flywheel_speed_rad_s, disc_speed_rad_s
    h_disc = (_rim(w_d, c, C_LINING_INNER_D, C_LINING_INNER_D2) * c[C_A_DISC_INNER_RIM]
              + _rim(w_d, c, C_LINING_OUTER_D, C_LINING_OUTER_D2) * c[C_A_DISC_OUTER_RIM])
    h_face_fw = _disc_face(w_f, c, C_FLYWHEEL_R, C_FLYWHEEL_R2)
    h_fw_air = (h_face_fw * c[C_A_FLYWHEEL_UNCOVERED_FACE]
                + _rim(w_f, c, C_FLYWHEEL_D, C_FLYWHEEL_D2) * c[C_A_FLYWHEEL_RIM])
    h_fw_engine = h_face_fw * c[C_A_FLYWHEEL_ENGINE_FACE]
    h_pp = (_disc_face(w_f, c, C_PP_R, C_PP_R2) * c[C_A_PP_FACE]
            + _rim(w_f, c, C_PP_INNER_D, C_PP_INNER_D2) * c[C_A_PP_INNER_RIM]
            + _rim(w_f, c, C_PP_OUTER_D, C_PP_OUTER_D2) * c[C_A_PP_OUTER_RIM])
    return h_disc, h_fw_air, h_fw_engine, h_pp


@njit(cache=True, _nrt=False)
def advance(state, c, t_end, friction_work_J, flywheel_speed_rad_s, disc_speed_rad_s):
    """Integrate to t_end [s] with the heat friction_work_J - state[S_WORK] [J] spread evenly
    over the period, convection at the given face speeds [rad/s]; returns OK, or BAD_TIME
    (t_end not finite and after the state's time), BAD_WORK (work not finite or
    decreasing), BAD_SPEED (a speed not finite), with the state unchanged."""
    dt = t_end - state[S_T]
    if not dt > 0.0 or not math.isfinite(dt):
        return BAD_TIME
    heat = friction_work_J - state[S_WORK]
    if not heat >= 0.0 or not math.isfinite(heat):
        return BAD_WORK
    if not (math.isfinite(flywheel_speed_rad_s) and math.isfinite(disc_speed_rad_s)):
        return BAD_SPEED
    h_d, h_f_air, h_f_eng, h_p = convection_conductances(c, flywheel_speed_rad_s, disc_speed_rad_s)
    t_air, t_eng = c[C_T_AIR], c[C_T_ENGINE]
    g_f, g_p = c[C_G_DISC_FLYWHEEL], c[C_G_DISC_PRESSURE_PLATE]
    g_crank, g_cover = c[C_G_CRANKSHAFT], c[C_G_COVER]
    c_d = c[C_CAPACITY_DISC] / dt
    c_f = c[C_CAPACITY_FLYWHEEL] / dt
    c_p = c[C_CAPACITY_PRESSURE_PLATE] / dt
    q_lining = c[C_LINING_SHARE] * heat / dt        # both interfaces, Eq. (33) Z = 2
    q_steel = 0.5 * (heat / dt - q_lining)          # each of flywheel and pressure plate

    # Backward Euler of Eqs. (34)-(36) in increment form (rest stays exactly at rest):
    # a_i dT_i - sum_j G_ij dT_j = r_i, r_i = net heat rate into body i at the old
    # temperatures; the arrow (flywheel and pressure plate coupled only through the disc)
    # solved in closed form
    t_d, t_f, t_p = state[S_DISC], state[S_FLYWHEEL], state[S_PRESSURE_PLATE]
    a_d = c_d + g_f + g_p + h_d
    a_f = c_f + g_f + h_f_air + h_f_eng + g_crank
    a_p = c_p + g_p + h_p + g_cover
    r_d = q_lining + g_f * (t_f - t_d) + g_p * (t_p - t_d) - h_d * (t_d - t_air)
    r_f = q_steel - g_f * (t_f - t_d) - h_f_air * (t_f - t_air) - (h_f_eng + g_crank) * (t_f - t_eng)
    r_p = q_steel - g_p * (t_p - t_d) - (h_p + g_cover) * (t_p - t_air)
    d_disc = (r_d + g_f * r_f / a_f + g_p * r_p / a_p) / (a_d - g_f * g_f / a_f - g_p * g_p / a_p)
    disc = t_d + d_disc
    flywheel = t_f + (r_f + g_f * d_disc) / a_f
    pressure_plate = t_p + (r_p + g_p * d_disc) / a_p

    # the books, with the increments at the new temperatures: generated = stored +
    # convected + conducted out closes by construction
    state[S_CONVECTED] += dt * (h_d * (disc - t_air) + h_f_air * (flywheel - t_air)
                                + h_f_eng * (flywheel - t_eng) + h_p * (pressure_plate - t_air))
    state[S_CONDUCTED_OUT] += dt * (g_crank * (flywheel - t_eng) + g_cover * (pressure_plate - t_air))
    state[S_GENERATED] += heat
    t0 = c[C_T_INITIAL]
    state[S_STORED] = (c[C_CAPACITY_DISC] * (disc - t0) + c[C_CAPACITY_FLYWHEEL] * (flywheel - t0)
                       + c[C_CAPACITY_PRESSURE_PLATE] * (pressure_plate - t0))
    state[S_DISC], state[S_FLYWHEEL], state[S_PRESSURE_PLATE] = disc, flywheel, pressure_plate
    state[S_WORK] = friction_work_J
    state[S_T] = t_end
    return OK
