scenario:
  name: paper
  random_seed: 1
  tick_ns: 1000000
  duration_s: 30.0
  vehicle_id: 1
  mode: lockstep
  speed_factor: 1.0
  realtime_priority: 20
plant:
  model: level_k
  mass: 0.5
  ix: 1.5e-3
  iy: 1.5e-3
  iz: 2.8e-3
  arm_length: 8.84e-2
  gravity: 9.81
  drag: 0.0
initial:
  position: [2.5, 0.0, 6.0]
  theta: 0.2617993877991494
  psi: -0.7853981633974483
  x1: 0.5
  x2: 0.5
  vz: 0.0
  theta_rate: 0.0
  psi_rate: 0.0
guidance:
  law: constant
  constant:
    vx: 1.5707963267948966
    vy: 0.0
    psi: 0.0
    theta: 0.0
  sine_heading:
    speed: 1.0
    psi0: 0.0
    amplitude: 0.3
    frequency_hz: 0.05
  orbit:
    center_x: 0.0
    center_y: 0.0
    radius: 10.0
    speed: 2.0
    direction: 1
    phase: 0.0
  lemniscate:
    center_x: 0.0
    center_y: 0.0
    half_width: 8.0
    height: 8.0
    period_s: 30.0
    phase: 0.0
  pursuit:
    target_x: 20.0
    target_y: 10.0
    target_vx: 1.0
    target_vy: 0.0
    target_radius: 0.0
    target_speed: 1.0
    gain: 1.0
    max_closing_speed: 2.0
  waypoints:                # a polygon with curvature-continuous turns (docs/guidance.md)
    points: [{x: 0.0, y: 0.0}, {x: 20.0, y: 0.0}, {x: 20.0, y: 20.0}, {x: 0.0, y: 20.0}]
    closed: true             # back to points[0], round and round
    speed: 2.0               # V [m/s]
    turn_radius: 4.0         # R [m]: smallest turn radius (0: use switching_radius)
    switching_radius: 0.0    # r [m]: turns start r before a corner (0: use turn_radius)
    transition_length: 2.0   # L_r [m]: each curvature ramp (turn_radius)
  follow:                    # follow another vehicle of a fleet (docs/fleet.md): pursue its point back/left of it; needs plant.drag > 0
    leader: 0                # the leader's fleet index
    back: 5.0                # [m] behind the leader along its course
    left: 0.0                # [m] to its left
    gain: 1.0                # K [1/s]
    max_closing_speed: 2.0   # c [m/s]
  limits:
    max_yaw_rate: 3.0
    max_yaw_accel: 20.0
    max_accel: 20.0
  position_gain: 0.0
disturbance:
  tau_d1:
    - {amplitude: 0.5, frequency_hz: 0.1, phase: 0.0}
  tau_d2: []
  tau_d3:
    - {amplitude: 2.0e-5, frequency_hz: 0.1, phase: 0.0}
  tau_d4: []
  wind_x: []
  wind_y: []
  wind_z: []
  random_phases: false
controller:
  k0: 5.0
  k1: 100.0
  k2: 200.0
  gamma: 10.0
  alpha_star: 1.0
  d2_min: 0.2
  fourier:
    harmonics: 5
    period_s: 30.0
  adaptation:
    gain1: 100.0
    gain2: 100.0
    leakage: 0.0
  terminal:
    enabled: true
    eps0: 1.0e-6
    blend_s: 0.0
  preliminary:
    u0: 0.5
    duration_s: 0.2
  options:
    o1_k0z1_compensation: false
    o2_delta1_dot_compensation: false
    dsc_tau_s: 0.0
    u1_tilde_limit: 0.0
    u1_limit: 0.0
    detector_deadband: 0.0
  turning:
    enabled: false
    k: 2.0
    rate_eps: 0.05
    automatic: false         # true: paper's law where psi*' = 0, turning law where not, blended (docs/guidance.md)
    rate_low: 0.02           # [rad/s] |psi*'| at or below: the paper's law
    rate_high: 0.2           # [rad/s] |psi*'| at or above: the turning law
  pitch:
    gain_over_iy: 0.09
    zero_s: 10.0
    pole_s: 0.1
  altitude:
    z_ref: 6.0
    kp: 4.0
    kd: 4.0
  yaw_rate_gain: 50.0
monitor:
  reach_threshold: 1.0e-3
  max_reaching_time_s: 2.0
  s2_bound_after_reach: 1.0e-2
  states_after_s: 0.5
  x0_bound: 0.07
  x1_bound: 1.0e-3
  x2_bound: 1.0e-2
  rms_after_s: 5.0
  rms_s2_bound: 1.0e-3
  u1_transient_s: 0.5
  max_du1: 0.1
  path:
    enabled: false
    after_s: 5.0
    cross_track_rms_bound: 0.1
    cross_track_max_bound: 0.3
    settle_band: 0.1
    max_settling_time_s: 5.0
    heading_error_rms_bound: 0.05
    effort_u1_bound: 1000.0
  capture:
    enabled: false
    radius: 0.5
    max_time_s: 20.0
variants:
  initial: amsmc-ssosm
  standbys: [hover]
  schedule: []
  external: []
  bumpless:
    enabled: true
    offset_tau_s: 0.5
  fosm:
    gain: 3.0
    boundary_layer: 2.0e-3
  sta:
    k_a: 3.3541019662496847
    k_b: 5.5
  pid:
    heading_kp: 5.0
    heading_kd: 0.02
    derivative_tau_s: 0.01
    lateral_gain: 1.0
    yaw_rate_limit: 10.0
    speed_kp: 20.0
    speed_ki: 100.0
    integral_limit: 5.0
    accel_limit: 50.0
  hover:
    heading_gain: 2.0
    yaw_rate_limit: 1.0
    speed_gain: 25.0
    accel_limit: 2.0
  plugins: []
uncertainty:                 # realism options, all off here (docs/robustness.md); seeded by scenario.random_seed
  model:                     # the controllers' model of the vehicle = the plant's value x factor
    mass_factor: 1.0
    iy_factor: 1.0
    iz_factor: 1.0
  sensor:                    # the controllers measure the state delay_steps ago plus white noise (std per state)
    delay_steps: 0
    noise:
      position: 0.0          # [m]
      velocity: 0.0          # [m/s]
      theta: 0.0             # [rad]
      theta_rate: 0.0        # [rad/s]
      psi: 0.0               # [rad]
      psi_rate: 0.0          # [rad/s]
  actuator:                  # the plant limits the applied u1 and yaw rate (0: none), then lags them (tau 0: none)
    u1_limit: 0.0            # [m/s^2]
    u1_tau_s: 0.0            # [s]
    yaw_rate_limit: 0.0      # [rad/s]
    yaw_rate_tau_s: 0.0      # [s]
  disturbance:               # once per run: each amplitude x U[min, max], each phase + U[-spread, spread]
    amplitude_min: 1.0
    amplitude_max: 1.0
    phase_spread: 0.0        # [rad]

events: []
fleet:                       # many vehicles in one run (docs/fleet.md): this file's vehicle x count
  count: 1                   # 1: one vehicle; N: ids scenario.vehicle_id .. + N - 1
  pattern: grid              # start positions about initial.position: grid (rows of columns along y, behind each other along -x) or line (along y)
  spacing_m: 5.0             # between neighbours [m]
  columns: 0                 # grid: vehicles per row (0: ceil(sqrt(count)))
  vehicles: []               # per-vehicle overrides, as --set takes them: [{index: 3, set: ["initial.psi=0.3", "variants.initial=pid"]}]
  min_separation_m: 0.0      # > 0: the fleet verdict fails when two vehicles come closer [m]
dds:
  domain: 0
  window: 1024
  watchdog_s: 2.0
  discovery_timeout_s: 15.0
  failover_timeout_s: 0.05
  invalid_hold_steps: 10
  discovery: unicast
  isolation: tag
security:
  dir: ""
supervision:
  plant: never
  guidance: never
  disturbance: never
  monitor: never
  controller: on-failure
  restart_limit: 10
  backoff_s: 0.2
  backoff_max_s: 2.0
  stop_grace_s: 0.5
hosts: []
placement:
  plant: ""
  guidance: ""
  disturbance: ""
  monitor: ""
  controllers: []
