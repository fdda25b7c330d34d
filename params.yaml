# dpmpbkit: every constant of the study. Units follow the paper: *_deg in degrees,
# *_rad in radians, *_s seconds, *_n newtons, *_m metres. Paper symbols in comments.
# Loaded and validated by dpmpbkit.config.load_params: an unknown or missing key, a
# wrong type or an impossible value stops with a message naming the key.

seed: 0                               # one seed for the whole pipeline

robot:                                # the simulated humanoid (SPEC section 2)
  timestep_s: 0.002                   # physics step
  control_period_s: 0.2               # 5 Hz, the paper's execution period of h
  muscle_stiffness_n_per_m: 300000.0  # stiffness of each muscle's length servo
  muscle_damping_ns_per_m: 6000.0
  muscle_max_tension_n: 1500.0        # pull-only: tension in [0, this]
  muscle_moment_arm_m: 0.07           # radius of the six muscles around each ankle
  target_tension_n: 100.0             # constant target muscle tension (paper: 100 N)
  command_ramp_s: 0.1                 # the muscle-length servo ramps to a new theta_ref over this time, at
                                      #   every control rate (a new command restarts it from the servo's target)
  servo_stiffness_nm_per_rad: 3000.0  # spine and elbow position servos
  servo_damping_nms_per_rad: 100.0
  settle_s: 2.0                       # standing still after every reset
  fall_tilt_deg: 30.0                 # torso tilt that counts as a fall
  fall_height_m: 0.6                  # pelvis height below which the robot has fallen
  noise:                              # seeded Gaussian sensor noise, standard deviations
    zmp_m: 0.0005
    tension_n: 0.5
    length_m: 1.0e-5

shoes:                                # sole contact models (MuJoCo solref, solimp, friction)
  Hard-Bare:
    solref: [0.004, 1.0]
    solimp: [0.95, 0.99, 0.001, 0.5, 2.0]
    friction: 1.0
    meaning: the robot's bare hard rubber sole
  Hard-White:
    solref: [0.005, 1.0]
    solimp: [0.93, 0.99, 0.002, 0.5, 2.0]
    friction: 0.8
    meaning: a hard-soled sneaker, a little smoother than the bare sole
  Soft-Pink:
    solref: [0.02, 1.0]
    solimp: [0.5, 0.95, 0.01, 0.5, 2.0]
    friction: 1.0
    meaning: a soft foam sole that sinks a few millimetres
  Soft-Navy:
    solref: [0.025, 0.9]
    solimp: [0.45, 0.95, 0.012, 0.5, 2.0]
    friction: 0.9
    meaning: a slightly softer, bouncier foam sole

collect:                              # E1, paper section II-B. See README: theta constants scaled by 0.025
  methods: [random, gradual, proposed]
  steps_per_state: 300                # 300 time steps per body state
  n_cnt: 50                           # N_cnt (paper 50)
  c_diff_rad: 0.00005                 # C_diff (paper 0.002)
  c_init_diff_rad: 0.0025             # C^init_diff (paper 0.1)
  theta_min_rad: -0.025               # theta_min (paper -1.0)
  theta_max_rad: 0.025                # theta_max (paper 1.0)
  random_step_rad: 0.025              # Random(-1.0, 1.0) of Random Collection (paper 1.0)
  spine_pitch_deg: [-5.0, 0.0, 5.0]   # theta_s-p
  ankle_offset_deg: [-5.0, 0.0, 5.0]  # theta^offset_a-p
  shoe: Hard-Bare

model:                                # DPMPB, paper section II-A
  n_pb: 2                             # N_p, dimension of the parametric bias p
  encoder_units: [200, 100, 30]       # FC layers after the input layer (N_s + N_u + N_p)
  lstm_units: 30
  lstm_layers: 2
  decoder_units: [30, 100, 200]       # FC layers before the output layer (N_s)

train:                                # ours to choose (the paper does not say)
  epochs: 300
  learning_rate: 0.001                # Adam (AdamW when weight_decay > 0) for the weights W
  pb_learning_rate: 0.03              # for the parametric biases p_k (chosen by held-out error, README)
  weight_decay: 0.0                   # decoupled weight decay on W (not on p)
  batch_size: 32
  sequence_length: 20                 # transitions per training window
  window_stride: 5                    # steps between the starts of training windows
  holdout_fraction: 0.2               # part of every body state's data held out for evaluation:
  holdout_block: 30                   # blocks of this many steps, every 5th block (1 / fraction) held out
  rollout_steps_eval: 6
  trainer: compiled                   # compiled: numba kernels, a hand-written backward pass (bench train, README);
                                      #   autograd: PyTorch's. The same loss and AdamW, float32 both

online:                               # E4, paper section II-D
  n_thre: 50                          # N^online_thre
  n_max: 50                           # N^online_max
  n_batch: 50                         # N^online_batch = N_max
  n_epoch: 1                          # N^online_epoch
  learning_rate: 0.1                  # MomentumSGD (not in the paper; chosen on trained states, README)
  momentum: 0.9                       # (not in the paper)
  online_steps: 45
  test_states_deg: [[-5.0, 0.5], [5.0, -0.5]]   # (theta_s-p, theta^offset_a-p)

control:                              # paper section II-E
  n_step: 6                           # N_step
  n_epoch: 3                          # N^control_epoch
  n_batch: 10                         # N^control_batch
  gamma_max: 0.1                      # gamma_max
  c_f: 0.0                            # C_f
  c_l: 30.0                           # C_l
  c_u: 3.0                            # C_u

push:                                 # E5-E7
  force_n: 30.0
  duration_s: 0.2
  link: chest                         # the body pushed, forward (+x), at its centre of mass
  trials: 5
  steps: 30                           # 6 s at 5 Hz
  body_state_deg: [0.0, 0.0]          # (theta_s-p, theta^offset_a-p)
  pd1: [0.0025, 0.0025]               # (K_P rad/m, K_D rad/(m/s)): paper (0.1, 0.1) x 0.025, the theta scale of collect
  pd2: [0.00075, 0.0025]              # paper (0.03, 0.1) x 0.025
  wrong_pb_states_deg: [[-5.0, -0.5], [5.0, 0.5]]
  cost_variants: [[0.0, 3.0], [1.0, 3.0], [0.0, 10.0]]   # (C_f, C_u) with C_l = 30
  standing_steps: 5                   # steps standing at theta_ref = 0 before each push (z_ref, offset)
  max_push_delay_s: 0.2               # push phase: seeded uniform in [0, this) within the first step
  pd_tuning_kp: [-0.3, -0.1, -0.03, -0.01, -0.003, 0.0, 0.003, 0.01, 0.03]   # tuned PD: grid searched, rad/m
  pd_tuning_kd: [-0.01, -0.003, -0.001, 0.0, 0.001, 0.003, 0.01]  # rad/(m/s)
  pd_tuning_trials: 3                 # tuning trials per gain pair, seeded apart from evaluation

shoe_experiment:                      # E8, the real-robot experiment emulated
  train_shoes: [Hard-Bare, Soft-Pink, Soft-Navy]
  postures:                           # name: [theta_s-p deg, theta_e-p deg]
    M: [-5.0, 0.0]
    Z: [0.0, 0.0]
    P: [5.0, 0.0]
    U: [0.0, -60.0]
  online_start: Hard-Bare/U
  online_tests: [Soft-Pink/U, Soft-Navy/Z, Hard-White/Z]
  pushes:                             # [state, force N, C_f, C_l, C_u]
    - [Hard-Bare/Z, 15.0, 0.0, 30.0, 3.0]
    - [Soft-Pink/Z, 10.0, 0.0, 3.0, 1.0]

train_runs:                           # E2 and E8: one DPMPB per run, trained on data/collect/<data>.npz,
                                      # collected with <method>; learn_pb false holds every p at 0;
                                      # open_loop_steps > 0 (ours): the loss adds an open-loop rollout
  random: {data: random, method: random, learn_pb: true, open_loop_steps: 0}
  gradual: {data: gradual, method: gradual, learn_pb: true, open_loop_steps: 0}
  proposed: {data: proposed, method: proposed, learn_pb: true, open_loop_steps: 0}
  proposed_nopb: {data: proposed, method: proposed, learn_pb: false, open_loop_steps: 0}   # the no-PB baseline
  shoes: {data: shoes, method: proposed, learn_pb: true, open_loop_steps: 0}   # E8: 12 shoe x posture states
  ours: {data: drawn, method: proposed, learn_pb: true, open_loop_steps: 6}    # ours (E9): drawn body states
  ours_member1: {data: drawn, method: proposed, learn_pb: true, open_loop_steps: 6}   # ours (E9): the ensemble's other
  ours_member2: {data: drawn, method: proposed, learn_pb: true, open_loop_steps: 6}   #   members (other training seeds)

drawn_states:                         # ours (E9): the body states of our design's training data, drawn
  n_states: 9                         # continuously with one state per stratum of each axis (a seeded
  spine_pitch_range_deg: [-5.0, 5.0]  # Latin hypercube); 300 steps each as in the paper (9 x 300 = 2700)
  ankle_offset_range_deg: [-5.0, 5.0]
  placement: stratum                  # stratum: each value uniform inside its stratum; lattice: on n evenly
                                      #   spaced levels from low to high, both ends included (README)
  standing_check_steps: 25            # a drawn state must stand this many periods at theta_ref = 0 (5 s), else it
                                      #   is redrawn in its strata (metrics/collect_drawn.json lists redraws)

generalisation:                       # E9 (ours): the push of push.* at a grid of body states, trained or not
  spine_pitch_deg: [-5.0, -2.5, 0.0, 2.5, 5.0]
  ankle_offset_deg: [-5.0, -2.5, -1.0, 0.0, 1.0, 2.5, 5.0]
  trials: 5                           # per state and controller; every controller meets the same trials
  standing_steps: 20                  # standing at theta_ref = 0: the model's 1-step z_x error
  online_repeats: 3                   # online adaptations from p = 0 per state, from different seeds
  online_epochs: {ours: 10}           # per training run: N^online_epoch of its designs' online adaptation (ours 10
                                      #   passes per new sample: README); a run not named: online.n_epoch, the paper's
  online_pb_prior: {ours: 0.02}       # per training run: weight lambda of a Gaussian prior on online p (ours:
                                      #   lambda/2 (p - mu)' Sigma^-1 (p - mu), mu and Sigma the mean and covariance
                                      #   of the model's trained p_k; a MAP estimate); a run not named: 0, the paper's
  control_epochs: {ours: 10}          # per training run: N^control_epoch of its designs' balance controller (ours 10,
                                      #   which the compiled controller affords: README); a run not named: control.n_epoch
  gate_threshold_m: 0.015             # validity gate (ours): hold theta_ref = 0 while the median |1-step
  gate_window: 10                     #   z_x prediction error| of the last gate_window steps exceeds this
  gate_latch: true                    # decide once per trial, from the steps standing before the push (false: every step)
  gate_pulse_rad: 0.005               # and hold when the model's predicted z_x response to a one-step pulse of
  gate_pulse_min_correlation: 0.8     #   this theta_ref correlates below this with its response at the trained
                                      #   states (chosen on seed 0 from 0.8 / 0.85 / 0.9 / 0.95, README)
  designs:                            # name: the training run whose model is used (members: the other runs of
                                      #   an ensemble with it, ours), validity gate on/off, and what acts while
                                      #   the gate holds (none: theta_ref = 0; pd_tuned: E5's PD)
    paper: {run: proposed, members: [], gate: false, fallback: none}   # E1/E2 as the paper ran them (3 x 3 grid)
    paper_gated: {run: proposed, members: [], gate: true, fallback: none}   # ablation: the paper's model, our gate
    drawn: {run: ours, members: [ours_member1, ours_member2], gate: false, fallback: none}   # ablation: ours, no gate
    ours: {run: ours, members: [ours_member1, ours_member2], gate: true, fallback: none}   # ours: drawn body states
                                      #   (drawn_states), open-loop training, an ensemble of 3 models, the gate
    ours_pd_fallback: {run: ours, members: [ours_member1, ours_member2], gate: true, fallback: pd_tuned}   # ours, the
                                      #   tuned PD acting where the gate holds
  workers: 2                          # body states run in parallel: processes, or the CPUs of a local Ray
  executor: processes                 # processes (forked here) | ray (each state a Ray task; a cluster's if
                                      #   RAY_ADDRESS is set: the report's Ablations); the same results

control_rate:                         # E10 (ours): the push of push.* at (0, 0) at higher control rates
  periods_s: [0.2, 0.066, 0.02, 0.01] # 5, 15.2, 50, 100 Hz (whole numbers of 2 ms physics steps); the first is E1-E9's
  long_horizon_steps: [6, 18, null, null] # N_step covering the paper's 1.2 s (6, 18 periods); null: no model of its own
  train_epochs: [300, 300, null, null]  # per rate: epochs of its Proposed model (E2's 300 at 5 Hz). null at 50 and 100 Hz:
                                      #   their own models' DPMPB never moved theta_ref (= None, report E10), so those
                                      #   rates run the 5 and 15 Hz models re-planned every period instead
  trials: 5
  online_repeats: 3                   # online adaptations at (0, 0) per rate with a model, from p = 0 (N_thre and updates in seconds)
  online_buffer_steps: [50, 152, null, null]  # N_max = N_batch of the online update: 10 s as at 5 Hz (the first is
                                      #   online.n_max); null where the rate has no model of its own
  pd_filter_s: 0.066                  # the tuned PD reads z_x averaged over this time, de/dt as its change over it
                                      #   (at 5 and 15 Hz: one period, the plain PD; report, E10)
  model_candidates: 2                 # per rate above 5 Hz with a model: Proposed models trained from this many
                                      #   training seeds on the same data (ours; dvc.yaml's rate_model lists each).
                                      #   At every rate the controller takes the one with the fewest falls, then the
                                      #   lowest E_z, on the tuned PD's own tuning trials, as the PD's gains are chosen.
                                      #   2, not 3: a third fits no 8-min E10 and helps only at 15 Hz (e10_model_candidates)

render:                               # the clips of a push trial (render stage and command; ours)
  width_px: 400
  height_px: 300                      # the 3-D picture; strips of z_x and theta_ref below it
  fps: 12.5                           # frames per second of robot time (the clip plays in real time)
  before_push_s: 0.6                  # shown before the push starts
  camera_distance_m: 3.2
  camera_azimuth_deg: 90.0            # looking along +y: the push (+x) goes left to right
  camera_elevation_deg: -10.0
  gif_colors: 128                     # palette per frame: 64 turns the orange arrow brown and the green polygon grey

myoleg:                               # E11: MyoSuite's MyoLeg (myo-sim), standing on its ankle muscles (SPEC 11)
  model: myolegs                      # myo_sim.load_spec's name: 80 muscles, 75 kg, a rigid torso
  timestep_s: 0.002                   # the model's own
  control_period_s: 0.2               # 5 Hz, as our robot's
  muscle_control_period_s: 0.01       # the muscle-length controller's update (100 Hz, Musashi's low level)
  command_ramp_s: 0.2                 # the ankle target moves to a new theta_ref over this time
  stance: {ankle_rad: 0.10, knee_rad: 0.05, hip_rad: 0.0}   # the centre of pressure 5-6 cm ahead of the
                                      #   ankle, mid-foot (support -3.9 to +16.3 cm): 0.08 rad stood 3.5 cm
                                      #   ahead, 2 cm from the heel edge, and fell backward at a -1 deg offset
  held_joints: [hip_flexion, hip_adduction, hip_rotation, knee_angle, mtp_angle]   # held by joint equalities:
                                      #   whole-body muscle control with one gain oscillates at the knee (SPEC 11)
  ankle_muscles: [soleus, gasmed, gaslat, tibant, edl, ehl, tibpost, perlong, perbrev, fdl, fhl]   # all 11
                                      #   muscles crossing each ankle, under the muscle-length controller
  state_muscles: [soleus, gasmed, gaslat, tibant, tibpost, perlong]   # f and l of s: the paper's six per ankle
  plantarflexors: [soleus, gasmed, gaslat, tibpost, perlong, perbrev, fdl, fhl]   # a weakness scales their force
  length_gain_per_m: 400.0            # k_p (kp 50 fell, 100-800 stood; 400: ankle stiffness 5-8 kN m/rad)
  velocity_gain_s_per_m: 5.0          # k_d (10 fell while settling)
  baseline_activation: 0.02           # a0
  excitation_noise: 0.01              # sway: the CoP's std over 60 s standing at most 4.6 mm on the grid (bench sim), a person's few mm
  floor: Barefoot                     # a body state's shoe on MyoLeg: its one foot-floor contact
  floor_solref: [0.05, 1.0]           # a sole softer than MuJoCo's default 0.02 (the heel pad): with 0.02 a
                                      #   30 N push leaves the foot rocking heel to toe for seconds
  settle:                             # after every reset: the pelvis held while the muscles activate, the
    hold_s: 1.0                       #   ankles damped while the body finds its lean (without this the
    damped_s: 2.0                     #   release throws it backward at a lean of -5 deg), then free
    free_s: 1.0
    ankle_damping_nms_per_rad: 300.0
  fall_tilt_deg: 30.0                 # torso tilt from its standing orientation that counts as a fall
  fall_height_m: 0.6                  # pelvis height (0.96 m standing)
  load_height_m: 0.3                  # a torso load sits this high above the torso's origin (chest height)
  noise:                              # seeded sensor noise, as our robot's
    zmp_m: 0.0005
    tension_n: 0.5
    length_m: 1.0e-5

myoleg_study:                         # E11: the study on MyoLeg; theta constants scaled by 0.6 from ours
  collect:                            #   (a -0.025 rad step falls backward on MyoLeg, SPEC 11)
    methods: [random, gradual, proposed]
    steps_per_state: 300
    n_cnt: 50
    c_diff_rad: 0.00003
    c_init_diff_rad: 0.0015
    theta_min_rad: -0.015
    theta_max_rad: 0.015
    random_step_rad: 0.015
    spine_pitch_deg: [-5.0, 0.0, 5.0] # torso lean (hip flexion): the spine's analogue
    ankle_offset_deg: [-1.0, 0.0, 1.0]  # ankle calibration offset: 1.7 cm/deg of standing CoP, so +-1 deg
                                      #   keeps it 2-10 cm ahead of the ankle (+-1.5 fell at the corners)
    shoe: Barefoot
  push:
    force_n: 45.0                     # 30 N dies out within 2 s, 60 N leaves the foot rocking, 100 N falls
    duration_s: 0.2
    link: torso
    trials: 5
    steps: 30
    body_state_deg: [0.0, 0.0]
    pd1: [0.0015, 0.0015]             # the paper's PD1 x 0.015 (ours x 0.6)
    pd2: [0.00045, 0.0015]
    wrong_pb_states_deg: [[-5.0, -1.0], [5.0, 1.0]]
    cost_variants: [[0.0, 3.0], [1.0, 3.0], [0.0, 10.0]]
    standing_steps: 5
    max_push_delay_s: 0.2
    pd_tuning_kp: [-0.5, -0.3, -0.2, -0.1, -0.03, 0.0, 0.03, 0.1]   # both signs: on MyoLeg the usual sign falls
    pd_tuning_kd: [-0.03, -0.01, 0.0, 0.01, 0.03, 0.06, 0.1]   # (0.03 was best on seed 0 at the edge of [-0.03, 0.03])
    pd_tuning_trials: 3
  train_epochs: 300
  train_runs: {random: random, gradual: gradual, proposed: proposed, ours: drawn, ours_member1: drawn,
               ours_member2: drawn}    # the runs of train_runs trained on MyoLeg: their data
  drawn_states:                       # ours: 9 states drawn as for our robot, over MyoLeg's grid ranges
    n_states: 9
    spine_pitch_range_deg: [-5.0, 5.0]
    ankle_offset_range_deg: [-1.0, 1.0]
    placement: stratum
    standing_check_steps: 25
  generalisation:                     # E9 on MyoLeg: our best design (ours) against None and the tuned PD
    spine_pitch_deg: [-5.0, -2.5, 0.0, 2.5, 5.0]
    ankle_offset_deg: [-1.0, -0.5, 0.0, 0.5, 1.0]
    trials: 5
    standing_steps: 20
    online_repeats: 3
    online_epochs: {ours: 10}
    online_pb_prior: {ours: 0.02}
    control_epochs: {ours: 10}
    gate_threshold_m: 0.015
    gate_window: 10
    gate_latch: true
    gate_pulse_rad: 0.003             # our robot's 0.005 x 0.6, the theta scale of myoleg_study.collect
    gate_pulse_min_correlation: 0.8
    designs:
      ours: {run: ours, members: [ours_member1, ours_member2], gate: true, fallback: none}
    workers: 2
    executor: processes
  online_test_states_deg: [[-5.0, 0.1], [5.0, -0.1]]  # E4 on MyoLeg: the paper's (-5, 0.5), (5, -0.5) with the
                                      #   offset scaled as the grid's (+-5 -> +-1 deg)
  body_changes:                       # E11: each body change's effect on the push response (None), measured
    loads: [[5.0, 0.0], [5.0, 0.15], [10.0, 0.15]]  # torso load: kg, m ahead of the torso (a backpack worn in front)
    plantarflexor_scales: [0.5, 0.25] # MyoSuite's sarcopenia halves every muscle's force; x0.25 as the issue asks
    trials: 5
    step_rad: 0.01                    # SPEC 11: +0.01 rad first moves the CoP 1.9 cm back
    step_s: 3.0
    sample_s: 0.01
