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

Compiled (numba, scalars only) because the network's period step calls them every
period (clutch_thermal.network_step); the geometry's squares and Pr^(1/3) come in
precomputed, with the arithmetic of the correlations above in this order.
"""
import math

from numba import njit

DISC_TRANSITION_REYNOLDS = 2.4e5


@njit(cache=True, _nrt=False)
def rotating_disc_coefficient(omega_rad_s, outer_radius_m, outer_radius_sq_m2, air_viscosity_m2_s,
                              air_conductivity_W_mK, natural_W_m2K, fixed_W_m2K):
    """Mean coefficient of a disc face of outer radius r_o (r_o^2 given too) rotating at
    omega [W/(m^2 K)]; fixed_W_m2K replaces the correlation unless it is NaN."""
    if not math.isnan(fixed_W_m2K):
        return fixed_W_m2K
    reynolds = abs(omega_rad_s) * outer_radius_sq_m2 / air_viscosity_m2_s
    if reynolds < DISC_TRANSITION_REYNOLDS:
        nusselt = 0.36 * math.sqrt(reynolds)
    else:
        nusselt = 0.015 * reynolds ** 0.8 - 100.0
    forced = nusselt * air_conductivity_W_mK / outer_radius_m
    return max(forced, natural_W_m2K)


@njit(cache=True, _nrt=False)
def rotating_cylinder_coefficient(omega_rad_s, diameter_m, diameter_sq_m2, air_viscosity_m2_s,
                                  air_conductivity_W_mK, prandtl_cbrt, natural_W_m2K, fixed_W_m2K):
    """Mean coefficient of a cylindrical rim of diameter D (D^2 given too) rotating at omega
    [W/(m^2 K)]; prandtl_cbrt = Pr^(1/3); fixed_W_m2K replaces the correlation unless NaN."""
    if not math.isnan(fixed_W_m2K):
        return fixed_W_m2K
    reynolds = abs(omega_rad_s) * diameter_sq_m2 / air_viscosity_m2_s
    nusselt = 0.133 * reynolds ** (2.0 / 3.0) * prandtl_cbrt
    forced = nusselt * air_conductivity_W_mK / diameter_m
    return max(forced, natural_W_m2K)
