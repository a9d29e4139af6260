"""Convection coefficients of the rotating clutch parts in still air [W/(m^2 K)].

Not printed by Gkinis et al. (2019) (their ref. [21] has them); chosen here and documented
in ``data/gkinis2019_thermal.yaml``:

* faces (flywheel engine side, pressure plate transmission side, uncovered flywheel face):
  free rotating disc, Cobb & Saunders (1956), Re = omega r_o^2 / nu,
  laminar  Nu = 0.36 Re^0.5            (Re < 2.4e5),
  turbulent Nu = 0.015 Re^0.8 - 100    (Re >= 2.4e5),   h = Nu k_air / r_o;
* rims (inner and outer cylindrical surfaces): rotating cylinder in quiescent air,
  Nu_D = 0.133 Re_D^(2/3) Pr^(1/3), Re_D = omega D^2 / nu, h = Nu_D k_air / D.

Every coefficient is floored at the natural-convection coefficient (parts at rest), and a
fixed coefficient, when configured, replaces both correlations. Air properties are
constant (film-temperature effects ignored). Speeds enter as |omega|.
"""
import math

DISC_TRANSITION_REYNOLDS = 2.4e5


def rotating_disc_coefficient(omega_rad_s, outer_radius_m, params):
    """Mean coefficient of a disc face of outer radius r_o rotating at omega [W/(m^2 K)]."""
    if params.fixed_convection_W_m2K is not None:
        return params.fixed_convection_W_m2K
    reynolds = abs(omega_rad_s) * outer_radius_m ** 2 / params.air_kinematic_viscosity_m2_s
    if reynolds < DISC_TRANSITION_REYNOLDS:
        nusselt = 0.36 * math.sqrt(reynolds)
    else:
        nusselt = 0.015 * reynolds ** 0.8 - 100.0
    forced = nusselt * params.air_conductivity_W_mK / outer_radius_m
    return max(forced, params.natural_convection_W_m2K)


def rotating_cylinder_coefficient(omega_rad_s, radius_m, params):
    """Mean coefficient of a cylindrical rim of radius r rotating at omega [W/(m^2 K)]."""
    if params.fixed_convection_W_m2K is not None:
        return params.fixed_convection_W_m2K
    diameter = 2.0 * radius_m
    reynolds = abs(omega_rad_s) * diameter ** 2 / params.air_kinematic_viscosity_m2_s
    nusselt = 0.133 * reynolds ** (2.0 / 3.0) * params.air_prandtl ** (1.0 / 3.0)
    forced = nusselt * params.air_conductivity_W_mK / diameter
    return max(forced, params.natural_convection_W_m2K)
