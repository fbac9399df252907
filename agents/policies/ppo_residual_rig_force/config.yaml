args:
  algo: ppo
  env_id: ServoPneumaticForce-v0
  name: rig_force_s1
  runs_dir: /work/runs_rig
  resume: null
  seed: 1
  total_timesteps: 6000000
  n_envs: null
  config_dir: pneumatic_gym/rl/configs/rig
  eval_freq: 2000000
  eval_episodes: 4
  checkpoint_freq: 2000000
  torch_threads: 1
  progress_bar: false
hyperparams:
  n_envs: 64
  total_timesteps: 6000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
  env_kwargs:
    randomize: true
    nominal_params:
      gas_constant_j_per_kg_k: 287.05
      heat_capacity_ratio: 1.4
      air_viscosity_pa_s: 1.81e-05
      ambient_pressure_pa: 101325.0
      ambient_temperature_k: 293.15
      supply_pressure_pa: 701325.0
      supply_temperature_k: 293.15
      bore_diameter_m: 0.01
      rod_diameter_m: 0.004
      stroke_m: 0.1944741135489259
      dead_volume_1_m3: 1.3593368084648641e-06
      dead_volume_2_m3: 3.8459445164047314e-07
      piston_mass_kg: 0.05624232328616035
      load_mass_kg: 0.0
      inclination_rad: 0.0
      gravity_m_per_s2: 9.80665
      heat_transfer_diameter_m: 0.01
      heat_transfer_coeff_w_per_m2_k: 66.6343204768738
      bristle_stiffness_n_per_m: 102420.92392705765
      bristle_damping_n_s_per_m: 2.0
      viscous_friction_n_s_per_m: 4.742680262518345
      coulomb_friction_n: 1.8109327693387651
      static_friction_n: 2.2233137028627055
      stribeck_velocity_m_per_s: 0.016712495793589195
      leak_discharge_coeff: 1.0
      piston_seal_leak_area_m2: 1.4534899553163129e-09
      rod_seal_leak_area_m2: 6.376759013462415e-10
      port_radius_m: 0.0008
      spool_half_width_m: 0.0009
      port_count: 14.0
      inlet_discharge_coeff: 0.07014
      exhaust_discharge_coeff: 0.07014
      spool_mass_kg: 0.01
      spool_damping_n_s_per_m: 46.46333335258603
      spool_spring_n_per_m: 4000.0
      solenoid_gain_n_per_a: 18.63364013510715
      spool_travel_m: 0.0017000000000000001
      tube_length_m: 0.5
      tube_diameter_m: 0.0025
      tube_roughness_m: 1.5e-06
      tube_volume_in_chamber: 0.0
      laminar_pressure_ratio: 0.999
      contact_position_m: 0.0
      contact_stiffness_n_per_m: 0.0
      contact_damping_n_s_per_m: 0.0
      valve_flow_model: 1.0
      inlet_sonic_conductance_m3_per_s_pa: 3.9328e-09
      inlet_critical_pressure_ratio: 0.3
      exhaust_sonic_conductance_m3_per_s_pa: 3.9328e-09
      exhaust_critical_pressure_ratio: 0.3
      spool_offset_m: 1.0e-05
      solenoid_hysteresis_a: 0.01
      coil_time_constant_s: 0.001
      tube_model: 1.0
      stop_stiffness_n_per_m: 0.0
      stop_damping_n_s_per_m: 0.0
    ranges:
      bristle_stiffness_n_per_m:
      - 0.5
      - 2.0
      bristle_damping_n_s_per_m:
      - 0.5
      - 2.0
      viscous_friction_n_s_per_m:
      - 0.8
      - 1.25
      coulomb_friction_n:
      - 0.8
      - 1.25
      static_friction_n:
      - 0.8
      - 1.25
      stribeck_velocity_m_per_s:
      - 0.5
      - 2.0
      piston_seal_leak_area_m2:
      - 0.0
      - 3.0
      rod_seal_leak_area_m2:
      - 0.0
      - 3.0
      load_mass_kg:
      - 0.0
      - 1.0
      inclination_rad:
      - -0.2
      - 0.2
      supply_pressure_pa:
      - -100000.0
      - 100000.0
      inlet_discharge_coeff:
      - 0.8
      - 1.2
      exhaust_discharge_coeff:
      - 0.8
      - 1.2
      dead_volume_1_m3:
      - 0.7
      - 1.5
      dead_volume_2_m3:
      - 0.7
      - 1.5
      tube_length_m:
      - 0.5
      - 2.0
      contact_position_m:
      - -0.02
      - 0.02
      contact_stiffness_n_per_m:
      - 5000.0
      - 50000.0
      contact_damping_n_s_per_m:
      - 0.0
      - 50.0
      position_noise_m:
      - 0.0
      - 2.0e-05
      velocity_noise_m_per_s:
      - 0.0
      - 0.005
      pressure_noise_pa:
      - 0.0
      - 1000.0
      force_noise_n:
      - 0.0
      - 0.05
      latency_steps:
      - 1
      - 2
      position_resolution_m:
      - 1.0e-06
      - 1.0e-05
      pressure_lag_s:
      - 0.0005
      - 0.002
      tube_diameter_m:
      - 0.8
      - 1.6
      inlet_critical_pressure_ratio:
      - 0.7
      - 1.5
      exhaust_critical_pressure_ratio:
      - 0.7
      - 1.5
      coil_time_constant_s:
      - 0.5
      - 3.0
      solenoid_hysteresis_a:
      - 0.25
      - 2.0
      spool_offset_m:
      - -5.0e-06
      - 1.0e-05
    air_weight: 0.1
    action_rate_weight: 0.02
    tracking_kernel_weight: 0.8
    tracking_kernel_scale: 0.5
  eval_env_kwargs: {}
  residual:
    base: cascade_rig
    scale: 0.15
    gains:
      omega_rad_s: 40.0
      zeta: 1.0
      ki_n_per_m_s: 10000.0
      stiffness_n_per_m: 300.0
      force_bw_1_per_s: 99.42183309861477
      preview_lead_s: 0.03724584187529341
      prefilter_rad_s: 27.313085701908918
      friction_comp: 0.12946349463681578
      friction_time_s: 0.05
      mean_pressure_frac: 0.5541956596214119
      mean_pressure_bw_1_per_s: 20.0
      spool_lead_s: 0.004859349586103472
      mass_init_kg: 0.3
      rls_forgetting: 0.998
      friction_speed_m_per_s: 0.01
      velocity_filter_s: 0.003
      deadband_ramp: 0.005
      force_kp: 0.048272441950861715
      force_ki_1_per_s: 54.10962148768411
      approach_speed_m_per_s: 0.2695212896112105
      force_kv_1_per_s: 95.52906660328082
      friction_force_scale_n: 0.5
      approach_push: 1.0
      mass_floor_frac: 0.5
      jump_lead_s: 0.04897788193684436
      stiffness_damping: 0.0
    base_fingerprint: 52d72f0afa578ae6
  learning_rate: 0.0001
  n_steps: 256
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -2.0
versions:
  python: 3.11.7
  pneumatic_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
simulator_fingerprint: 19e14a83f02448c3
created: '2026-12-24T09:05:43'
