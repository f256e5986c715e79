# A fleet (docs/fleet.md): the paper's Section V vehicle x N on a grid, 5 m apart, each flying
# the paper's scenario from its own start (N = fleet.count, default 10; `--set fleet.count=100`).
# Everything below but scenario.name and the fleet block is configs/paper.yaml. In process:
# `quadsmc sim configs/fleet.yaml --out DIR` (per vehicle DIR/vehicles/ID/, the fleet's
# summary.json, separation.csv and fleet_top.png); one vehicle: `--vehicle ID`. Distributed:
# `quadsmc launch configs/fleet.yaml --out DIR [--shards S]` (the same outputs, byte for byte).
scenario:
  name: fleet
  random_seed: 1             # [R randomness] seeds the disturbance phases when random_phases is on
  tick_ns: 1000000           # [P V-A] fixed step 1e-3 s; controller at the same rate (ZOH) [R E27]
  duration_s: 30.0           # [P V-A] simulation window
  vehicle_id: 1
  mode: lockstep             # distributed runs: the plant owns the clock
  speed_factor: 1.0          # realtime mode only
  realtime_priority: 20      # realtime mode only: SCHED_FIFO priority of plant and controllers (others one less; 0: normal scheduling)

plant:
  model: level_k             # [R E3, E20] u1 and psi_dot* + u0 applied directly ("Level K")
  mass: 0.5                  # [P Table I] kg
  ix: 1.5e-3                 # [P Table I] kg m^2
  iy: 1.5e-3                 # [P Table I] kg m^2
  iz: 2.8e-3                 # [P Table I] kg m^2
  arm_length: 8.84e-2        # [P Table I] m
  gravity: 9.81              # [R defaults] m/s^2, kept in (3) [R E2]
  drag: 0.0                  # linear horizontal drag D [1/s]: none in the paper (docs/guidance.md)

initial:
  position: [2.5, 0.0, 6.0]  # [P V-A] p(0), m
  theta: 0.2617993877991494  # [P V-A] pi/12 rad
  psi: -0.7853981633974483   # [P V-A] -pi/4 rad  (x0(0) = -pi/4 [P V-B])
  x1: 0.5                    # [P V-B] x1(0), m/s -> x_dot(0) = pi/2, y_dot(0) = -0.7071 [R E24]
  x2: 0.5                    # [P V-B] x2(0), m/s
  vz: 0.0                    # [R E24]
  theta_rate: 0.0            # [R E24]
  psi_rate: 0.0              # [R E24] (Level D only; Level K starts at psi_dot* + u0(0))

guidance:
  law: constant              # [P V-A] the paper's constant velocity guidance
  constant:
    vx: 1.5707963267948966   # [P V-A] x_dot* = pi/2 m/s
    vy: 0.0                  # [P V-A] y_dot* = 0
    psi: 0.0                 # [P V-A] psi* = 0 (so d2 = 1 [P V-A, N E6])
    theta: 0.0               # [P V-A] theta* = 0
  # The other laws' blocks are not used by the paper scenario (docs/guidance.md).
  sine_heading:              # course psi0 + A sin(2 pi f t) at speed V; heading made flyable
    speed: 1.0
    psi0: 0.0
    amplitude: 0.3
    frequency_hz: 0.05
  orbit:                     # loiter circle
    center_x: 0.0
    center_y: 0.0
    radius: 10.0
    speed: 2.0
    direction: 1
    phase: 0.0
  lemniscate:                # figure 8: (A sin phi, (B/2) sin 2 phi), phi = phase + 2 pi t / T
    center_x: 0.0
    center_y: 0.0
    half_width: 8.0
    height: 8.0
    period_s: 30.0
    phase: 0.0
  pursuit:                   # chase a target: line p_T = (x, y) + (vx, vy) t, or a circle about (x, y) if target_radius > 0
    target_x: 20.0
    target_y: 10.0
    target_vx: 1.0
    target_vy: 0.0
    target_radius: 0.0
    target_speed: 1.0
    gain: 1.0                # K [1/s]
    max_closing_speed: 2.0   # c [m/s]: v_c = v_T + sat_c(K (p_T - p))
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
  limits:                    # what CheckFlyable lets through (the config check samples the run)
    max_yaw_rate: 3.0        # |psi*'| [rad/s]
    max_yaw_accel: 20.0      # |psi*''| [rad/s^2]
    max_accel: 20.0          # |v*' + D v*| [m/s^2]
  position_gain: 0.0         # K [1/s]: position feedback of orbit / lemniscate (0: none; the node then publishes ahead)

disturbance:                 # a sin(2 pi f t + phase); constants as f = 0, phase = pi/2
  tau_d1:                    # [R defaults] 0.5 N (about 10 % of m g) at 0.1 Hz along the thrust axis
    - {amplitude: 0.5, frequency_hz: 0.1, phase: 0.0}
  tau_d2: []                 # [R defaults] roll is held at zero
  tau_d3:                    # [R defaults] 2e-5 N m at 0.1 Hz (R_theta is weak: about +-1.1 deg)
    - {amplitude: 2.0e-5, frequency_hz: 0.1, phase: 0.0}
  tau_d4: []                 # [R defaults] not applied in Level K (ideal u0)
  wind_x: []                 # unmatched world force: off in the paper scenario
  wind_y: []
  wind_z: []
  random_phases: false

controller:
  k0: 5.0                    # [P V-B]
  k1: 100.0                  # [P V-B]
  k2: 200.0                  # [P V-B]
  gamma: 10.0                # [P V-B] SSOSM gain V_M
  alpha_star: 1.0            # [R ssosm, E18] 1 reproduces (23)
  d2_min: 0.2                # [R defaults, E6] G1: smallest admissible |d2| (d2 = 1 in heading-frame coordinates)
  fourier:
    harmonics: 5             # [R adaptation, defaults] N = 5: 11 basis functions
    period_s: 30.0           # [R adaptation, defaults] T_s = the simulation window
  adaptation:
    gain1: 100.0             # [R defaults] Q1^-1 = 100 I
    gain2: 100.0             # [R defaults] Q2^-1 = 100 I
    leakage: 0.0             # [R adaptation] sigma-modification off (faithful)
  terminal:
    enabled: true            # [R terminal-phase] terminal-phase guard
    eps0: 1.0e-6             # [R defaults] Level K value; engages at t = 2.7 s
    blend_s: 0.0             # [R terminal-phase] 0: alpha1 := 0 at the entry (the paper); > 0: it decays over this time [s]
  preliminary:
    u0: 0.5                  # [R terminal-phase, E22] used only if x0(t0) = 0
    duration_s: 0.2          # [R terminal-phase, E22]
  options:                   # [R options] all off by default
    o1_k0z1_compensation: false
    o2_delta1_dot_compensation: false
    dsc_tau_s: 0.0
    u1_tilde_limit: 0.0
    u1_limit: 0.0
    detector_deadband: 0.0
  turning:                   # the turning law for curved references (docs/guidance.md); off: the paper's scaled law
    enabled: false
    k: 2.0                   # x1 decay rate [1/s]
    rate_eps: 0.05           # regularisation of 1/psi_dot [rad/s]
    automatic: false         # true: paper's law where psi*' = 0, turning law where not, blended (docs/guidance.md)
    rate_low: 0.02           # [rad/s] |psi*'| at or below: the paper's law
    rate_high: 0.2           # [rad/s] |psi*'| at or above: the turning law
  pitch:                     # [P V-B] R_theta(s) = 0.09 Iy (1 + 10 s)/(1 + 0.1 s) [R E21]
    gain_over_iy: 0.09
    zero_s: 10.0
    pole_s: 0.1
  altitude:                  # [R defaults] tau1 = m (g + a_z)/c_theta, a_z = -4 (z - 6) - 4 z_dot
    z_ref: 6.0
    kp: 4.0
    kd: 4.0
  yaw_rate_gain: 50.0        # [R E20] k_r of the Level D yaw-rate loop

monitor:                     # verdict criteria (issue 2: the paper's claims as bounds)
  reach_threshold: 1.0e-3    # |s2| <= this counts as reached
  max_reaching_time_s: 2.0   # [P Fig. 2] s2 reaches zero in finite time (SSOSM, gamma = 10)
  s2_bound_after_reach: 1.0e-2
  states_after_s: 0.5
  x0_bound: 0.07             # [R E26] x0(0.5) = -0.064
  x1_bound: 1.0e-3
  x2_bound: 1.0e-2
  rms_after_s: 5.0
  rms_s2_bound: 1.0e-3
  u1_transient_s: 0.5        # after the reaching transient u1 must be continuous
  max_du1: 0.1               # m/s^2 per step (nu h = 0.01 plus the k2 s2 ripple)
  path:                      # path metrics (laws with a reference position only; off here)
    enabled: false
    after_s: 5.0
    cross_track_rms_bound: 0.1
    cross_track_max_bound: 0.3
    settle_band: 0.1
    max_settling_time_s: 5.0
    heading_error_rms_bound: 0.05
    effort_u1_bound: 1000.0
  capture:                   # pursuit: range to the target <= radius by max_time_s (off here)
    enabled: false
    radius: 0.5
    max_time_s: 20.0

variants:                    # controller variants, swappable live (none of this is in the paper)
  initial: amsmc-ssosm       # [P IV] the paper's law is the one active at t0 (and, with no swap, the only one applied)
  standbys: [hover]          # hot standbys, same input every step; order = failover priority (not applied unless swapped in)
  schedule: []               # reproducible swaps, e.g. [{t_s: 10.0, variant: amsmc-fosm}]; scheduled variants join the hot set
  external: []               # external controller variants by name (wire ids 200, 201, ...): programs in any language that join a running launch over DDS (docs/external-controller.md)
  bumpless:
    enabled: true            # align the incoming variant to the last applied command
    offset_tau_s: 0.5        # [s] decay of the u1 / yaw-rate transfer offsets: slow next to the s2 loop (1/k2 = 5 ms), fast next to the 0.1 Hz disturbance
  fosm:                      # amsmc-fosm: u1 = u1_bar - (K/d2) sat(s2/phi)
    gain: 3.0                # K [m/s^2] > |eps2| after a swap: the w2_hat drift the SSOSM's u1_tilde was cancelling reaches 1.7
    boundary_layer: 2.0e-3   # phi [m/s]: K/phi = 1500/s, (k2 + K/phi) h = 1.7 < 2 (stable in the layer); rms s2 after a 10 s swap ~ (K/phi)^-1/2: 1.46e-3 at 250/s, 0.80e-3 here
  sta:                       # amsmc-sta: super-twisting, Levant's gains for |d eps2/dt| <= L = gamma/2 = 5 [R E17]
    k_a: 3.3541019662496847  # 1.5 sqrt(L)
    k_b: 5.5                 # 1.1 L [m/s^3]
  pid:                       # classical baseline, tuned here for the paper scenario
    heading_kp: 5.0          # [1/s] = k0 [P V-B]: same heading decay as the paper's u0
    heading_kd: 0.02         # [-] small: in Level K the heading rate is the command itself
    derivative_tau_s: 0.01   # [s] filter of the heading-error rate
    lateral_gain: 1.0        # [s/m^2] u0 -= k x1 x2, so (x1^2/2)' = -k x1^2 x2^2 <= 0
    yaw_rate_limit: 10.0     # [rad/s] above the paper's u0(0) = 3.93 rad/s
    speed_kp: 20.0           # [1/s] x2 loop bandwidth ~ 20 rad/s
    speed_ki: 100.0          # [1/s^2] zero at 5 rad/s: 0.1 Hz disturbance rejected by ~ 1/160
    integral_limit: 5.0      # [m/s^2] anti-windup clamp of the integral term
    accel_limit: 50.0        # [m/s^2] |u1|
  hover:                     # safe fallback: hold heading, bring the speed error to zero gently
    heading_gain: 2.0        # [1/s]
    yaw_rate_limit: 1.0      # [rad/s]
    speed_gain: 25.0         # [1/s] |x2| ~ 0.023/25 = 1e-3 against the 0.1 Hz forward disturbance tau_d1 s_theta/m (the rms s2 bound)
    accel_limit: 2.0         # [m/s^2] about 0.2 g
  plugins: []               # controller plugins: [{name: my-pd, library: path/to/libmy_pd.so, params: {...}}], wire ids 100 + index (docs/control-room.md)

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

events: []                   # live changes at given times: [{t_s: 10.0, action: "swap pid"}, {t_s: 12.0, action: "set controller.gamma=200"}] (docs/control-room.md)
fleet:                       # many vehicles in one run (docs/fleet.md): this file's vehicle x count
  count: 10                  # 1: one vehicle; N: ids scenario.vehicle_id .. + N - 1
  pattern: grid              # start positions about initial.position: grid (rows of columns along y, behind each other along -x) or line (along y)
  spacing_m: 5.0             # between neighbours [m]
  columns: 0                 # grid: vehicles per row (0: ceil(sqrt(count)))
  vehicles: []               # per-vehicle overrides, as --set takes them: [{index: 3, set: ["initial.psi=0.3", "variants.initial=pid"]}]
  min_separation_m: 4.0      # > 0: the fleet verdict fails when two vehicles come closer [m]
dds:                         # distributed runs only (quadsmc launch / the quadsmc-* nodes)
  domain: 0                  # isolation domain: a local launch picks a free id for 0
  window: 1024               # guidance and disturbance run this many steps ahead of the plant
  watchdog_s: 2.0            # lockstep: no progress for this long -> error naming the role
  discovery_timeout_s: 15.0
  failover_timeout_s: 0.05   # real time: active controller late this long -> next standby takes over
  invalid_hold_steps: 10     # plant: an invalid command is replaced by the last valid one this
                             # many steps in a row, then the run stops naming the sender
  discovery: unicast         # multi-host (hosts:) only: unicast = every host's address as a peer
                             # (works on any network); multicast = participant discovery by
                             # multicast where the network carries it (docs/multihost.md)
  isolation: tag             # tag = a Cyclone discovery tag per launch; domain = a DDS domain id of
                             # its own, so any DDS implementation can join (docs/interop.md)

security:                    # DDS Security (authentication, access control, encryption)
  dir: ""                    # "" = off; a directory from `quadsmc security init DIR` = on

supervision:                 # what the launcher (and each agent) does when a role dies (docs/faults.md)
  plant: never               # never = the run stops naming it; only a controller can rejoin a run
  guidance: never
  disturbance: never
  monitor: never
  controller: on-failure     # on-failure = restarted; it rejoins as a standby (bumpless re-sync)
  restart_limit: 10          # restarts per controller variant in one run
  backoff_s: 0.2             # before the first restart, doubled per quick death ...
  backoff_max_s: 2.0         # ... up to this
  stop_grace_s: 0.5          # a role stopped (SIGSTOP) this long is killed, then handled as a death
hosts: []                    # [] = every process on this machine (quadsmc launch, loopback); else
                             # [{name: a, address: 10.0.0.1, interface: eth0}, ...] (docs/multihost.md)
placement:                   # which host runs which process (hosts[].name); all "" / [] with hosts: []
  plant: ""
  guidance: ""
  disturbance: ""
  monitor: ""
  controllers: []            # [{variant: amsmc-ssosm, host: b}, {variant: hover, host: c}]: every hot variant once
