# Parameters of the powertrain model beyond the topology: clutch, engine, road load,
# initial state, damping model and integrator. Values of Gkinis, Rahmani & Rahnejat (2019)
# Table A3 / Section 5 where printed; every other value is an ASSUMPTION with its reason.
source: Gkinis, Rahmani & Rahnejat (2019), Table A3 and Section 5, with documented assumptions

clutch:
  inner_radius [m]: 0.0925            # Table A3 r_i
  outer_radius [m]: 0.135             # Table A3 r_o
  # ASSUMPTION: Eq. 31 is the torque of one face; a single-plate dry clutch has two
  # (Eq. 33 uses Z = 2 for the heat). Z = 2 here too, so heat = torque x slip exactly.
  friction_faces [-]: 2
  # ASSUMPTION: radius converting slip speed [rad/s] into Table 1's sliding speed [m/s].
  # Table A1 lists 10.1 m/s flywheel speed at the 960 rpm (100.5 rad/s) idle: 0.1 m,
  # the inner radius of the friction material of Table A4.
  sliding_speed_radius [m]: 0.1
  # Input validation: clamp loads above this are clamped to it (external input is
  # untrusted). 20 % above the 10 kN full load of Table A1.
  max_clamp_load [N]: 12000.0

engine:
  # ASSUMPTION: the paper prints no engine torque. 250 N m: a light-truck engine given
  # throttle for take-off (about 2/3 of such an engine's peak torque). It sets how long
  # the clutch slips under high clamp load: with the Fig. 2 reconstruction the new lining
  # locks at 0.33 s (0.29 s at 100 N m, 0.40 s at 350 N m), and the longer the slip at
  # high clamp load, the more the unstable 12.9 Hz slip mode of the new lining grows
  # (README, "Judder"). Harmonic amplitude of the firing order (omega_p = 2 omega_e,
  # Eq. 30): a quarter of the mean, typical of a 4-cylinder four-stroke at low speed
  # (ref. [25]); at 2 x 16 Hz it lies above the judder band and barely matters.
  mean_torque [N m]: 250.0
  harmonic_amplitudes [N m]: [60.0]   # T_p1 (n = 1 of Eq. 30: the 2nd engine order)
  harmonic_phases [rad]: [0.0]        # phi_p
  firing_frequency_per_revolution [-]: 2.0   # omega_p = 2 omega_e (4-stroke, 4 cylinders)
  # ASSUMPTION: the engine map. The paper's engine is a constant mean torque, which runs
  # away with the clutch open and never returns to idle; a session of minutes needs an
  # engine that holds idle and follows a demand (the mean torque above is the default
  # demand; ClampLoad.engine_torque_demand changes it at run time). The mean torque is the
  # demand limited to [-motoring torque, full-load torque], the full-load torque falling
  # linearly from the rated to the cut-off speed (the governor's rev limit); an idle
  # governor (proportional speed controller, authority [-motoring, max torque]) raises it
  # to hold idle. Its maximum (150 N m) is below the take-off's 250 N m, so the paper's
  # take-off is computed exactly as before. Values of a light-truck diesel of this size:
  idle_speed [rad/s]: 100.0              # Section 5: 960 r/min
  idle_governor_gain [N m s/rad]: 5.0    # 0.26 s time constant on engine + flywheel
  idle_governor_max_torque [N m]: 150.0
  motoring_torque [N m]: 40.0            # closed-throttle friction and pumping
  full_load_torque [N m]: 400.0
  rated_speed [rad/s]: 420.0             # 4000 r/min
  cutoff_speed [rad/s]: 470.0            # 4500 r/min: no torque above

road_load:
  wheel_radius [m]: 0.34              # R_w
  vehicle_mass [kg]: 2500.0           # m_v
  rolling_resistance_coefficient [-]: 0.015   # mu_r
  air_density [kg/m^3]: 1.2922        # d_a
  frontal_area [m^2]: 2.8             # A_v
  drag_coefficient [-]: 0.37          # C_d
  grade [rad]: 0.0                    # delta (Eq. 27); the grade force m g sin(delta) is added
  gravity [m/s^2]: 9.81
  # ASSUMPTION: rolling resistance F_r sign(V) is regularised as F_r tanh(V / v_s) so the
  # standing vehicle does not chatter (a sign() switches every step at rest): below v_s it acts like a stiff
  # viscous damper. 1 mm/s.
  standstill_speed [m/s]: 0.001
  # ASSUMPTION: the service brake (ClampLoad.brake_torque): its torque acts against each
  # wheel's rotation, regularised at standstill like the rolling resistance over 1 cm/s
  # (a stiffer 1 mm/s would cap the explicit integrator's step), and is limited to
  # 8 kN m at the wheels (about 0.95 g for 2500 kg on 0.34 m wheels).
  brake_standstill_speed [m/s]: 0.01
  max_brake_torque [N m]: 8000.0

initial_state:
  # Section 5: engine at idle, 100 rad/s (960 rpm) at clutch actuation; everything on the
  # driving side of the clutch turns with it, everything behind the clutch is at rest
  # (vehicle take-off), all shafts unstressed.
  engine_speed [rad/s]: 100.0

damping:
  # printed: the c of Table A3. proportional: c = beta k (Eq. 22) with beta = 2 zeta /
  # omega_n (Eq. 23) of the chosen elastic mode of the slipping system (1 = lowest
  # non-zero natural frequency); zeta = 0.03 (Section 2.1).
  model: printed
  damping_ratio [-]: 0.03
  mode [-]: 1

integrator:
  # dop853: 8th-order Runge-Kutta at a fixed step, more accurate (1e-10 rad/s) than the
  # paper's RK4 (Section 5) at 10 us (1e-9 rad/s); rk4 stays available (method: rk4).
  # step model: the largest step that divides the publish period inside the method's
  # stability limit (x 0.8) with every decaying mode's amplification within 0.1 of its
  # exact decay, from the eigenvalues of this driveline (clutch_dynamics.stability.
  # model_step): 1/6 ms for dop853 at 1 kHz (220 us is its limit here), 1/17 ms for rk4.
  # A number [s] fixes the step instead. README, "Integration".
  method: dop853
  step [s]: model                     # inner step
