# Lumped thermal network of the dry clutch of Gkinis, Rahmani & Rahnejat (2019),
# "Integrated thermal and dynamic analysis of dry automotive clutch linings",
# Appl. Sci. 9(20):4287, Section 3 (Eqs. 32-36), Tables A2 and A4.
#
# Values printed by the paper are plain numbers with the table they come from.
# The paper's thermal network (its ref. [21], Gkinis et al. 2018, J. Zhejiang Univ.
# Sci. A 19:175-188) is not available here: every value it would have fixed is an
# assumption, written as {value: ..., reason: ...}. Units are in every key.

source: Gkinis, Rahmani & Rahnejat (2019), Appl. Sci. 9(20):4287, Tables A2 and A4

steel:                                     # flywheel and pressure plate, Table A4
  density [kg/m^3]: 7200
  specific heat [J/(kg K)]: 360
  thermal conductivity [W/(m K)]: 55

linings:                                   # Table A2 (mean values; the +- are not used)
  new:
    thermal conductivity [W/(m K)]: 0.652
    specific heat [J/(kg K)]: 542
    thermal diffusivity [m^2/s]: 8.3e-7    # density = k / (alpha c) = 1449 kg/m^3
  worn:
    thermal conductivity [W/(m K)]: 0.353
    specific heat [J/(kg K)]: 614
    thermal diffusivity [m^2/s]: 4.6e-7    # density = k / (alpha c) = 1250 kg/m^3

geometry:                                  # Table A4
  number of friction surfaces [-]: 2       # Z of Eq. (33): one interface each side of the disc
  lining inner radius [m]: 0.1
  lining outer radius [m]: 0.145
  lining thickness [m]: 0.01               # taken as the whole friction disc (one lumped body)
  pressure plate inner radius [m]: 0.1
  pressure plate outer radius [m]: 0.145
  pressure plate thickness [m]: 0.055
  flywheel inner radius [m]: 0.013
  flywheel outer radius [m]: 0.150
  flywheel thickness [m]: 0.05

assumptions:
  heat partition to lining [-]:
    value: null
    reason: >-
      null = thermal effusivity rule of Blok (1937) / Charron (1943): two semi-infinite
      bodies suddenly in sliding contact with equal surface temperature take the heat in
      the ratio of their effusivities e = sqrt(k rho c); the lining takes
      e_l / (e_l + e_s) at each interface (0.057 new, 0.040 worn against Table A4 steel).
      The paper's ref. [21] uses thermal resistances instead (not available). A number
      in [0, 1] here replaces the rule (name it calibrated if fitted).
  contact conductance lining-steel [W/(m^2 K)]:
    value: 5000.0
    reason: >-
      Not printed. Order of magnitude of a pressed organic-lining / cast-iron contact
      (contact conductances of non-metal/metal joints are 1e3-1e4 W/(m^2 K)); it is in
      series with the half thicknesses of lining (dominant, ~0.22 K/W) and steel, so the
      result is insensitive to it. Held constant whether the clutch is open or closed.
  crankshaft conductance [W/K]:
    value: 2.75
    reason: >-
      Not printed. Flywheel to crankshaft flange conduction, to the engine-compartment
      temperature: steel k = 55 W/(m K) through a 0.1 m long, 5e-3 m^2 path (k A / L).
  clutch cover conductance [W/K]:
    value: 0.5
    reason: >-
      Not printed. Pressure plate to clutch cover / bell housing through the diaphragm
      spring fulcrum and drive straps (small point contacts), to the ambient temperature.
  natural convection coefficient [W/(m^2 K)]:
    value: 5.0
    reason: >-
      Floor of every convection coefficient (still air, vertical surface, a few kelvin
      above ambient: 2-10 W/(m^2 K)); applies when the parts stand still.
  fixed convection coefficient [W/(m^2 K)]:
    value: null
    reason: >-
      null = speed-dependent forced convection: rotating free disc in still air
      (Cobb & Saunders 1956: laminar Nu = 0.36 Re^0.5 for Re < 2.4e5, turbulent
      Nu = 0.015 Re^0.8 - 100 above, Re = omega r_o^2 / nu) for the faces, and rotating
      cylinder in still air (Nu_D = 0.133 Re_D^(2/3) Pr^(1/3), Re_D = omega D^2 / nu,
      as quoted by Incropera et al., Fundamentals of Heat and Mass Transfer) for the
      rims. A number here replaces both by a fixed coefficient.
  air thermal conductivity [W/(m K)]:
    value: 0.0263
    reason: Dry air at 300 K (Incropera et al., Table A.4); film temperature effects ignored.
  air kinematic viscosity [m^2/s]:
    value: 1.589e-5
    reason: Dry air at 300 K (Incropera et al., Table A.4).
  air Prandtl number [-]:
    value: 0.707
    reason: Dry air at 300 K (Incropera et al., Table A.4).

conditions:                                # Section 5 of the paper
  initial temperature [degC]: 20.0         # all clutch elements at start
  ambient temperature [degC]: 20.0         # air around the clutch housing
  engine compartment temperature [degC]: 20.0  # engine side of the flywheel, crankshaft
