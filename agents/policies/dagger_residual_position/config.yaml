args:
  algo: ppo
  env_id: ServoPneumatic-v0
  name: dagger_s3
  seed: 3
  trainer: dagger
  env_kwargs: '{"randomize": true}'
  base: cascade
  scale: 2.0
  iterations: 4
  episodes: 40
  n_steps: 2000
  beta_decay: 0.5
  mix_block_steps: 50
  oracle: '{"samples": 8, "horizon_steps": 30, "knot_steps": 5, "tail_steps": 100,
    "update": "best", "bang_steps": [10, 30], "replan_steps": 4}'
  net_arch: 256,256
  fit_steps: 3000
  batch_size: 4096
  learning_rate: 0.001
  workers: 2
  validation_episodes: 48
  iterations_done: 4
hyperparams:
  env_kwargs:
    randomize: true
  residual:
    base: cascade
    scale: 0.5
    gains:
      omega_rad_s: 32.142898985335314
      zeta: 0.711398377720385
      ki_n_per_m_s: 11818.1810358024
      stiffness_n_per_m: 557.3059299603844
      force_bw_1_per_s: 90.90826290306772
      preview_lead_s: 0.029193389466775643
      prefilter_rad_s: 68.27150140157146
      friction_comp: 1.2377843847771604
      friction_time_s: 0.05
      mean_pressure_frac: 0.4516178664132238
      mean_pressure_bw_1_per_s: 20.0
      spool_lead_s: 0.0032647930768585146
      mass_init_kg: 0.4336839351883759
      rls_forgetting: 0.998
      friction_speed_m_per_s: 0.01
      velocity_filter_s: 0.003
      deadband_ramp: 0.005
      force_kp: 1.0
      force_ki_1_per_s: 20.0
      approach_speed_m_per_s: 0.05
      force_kv_1_per_s: 20.0
      friction_force_scale_n: 0.5
      approach_push: 0.0
      mass_floor_frac: 1.0
      jump_lead_s: 0.04897788193684436
      stiffness_damping: 1.0
    base_fingerprint: 16ca7559313e843d
    gate: 0.03
    gate_scale: 2.0
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
      pi:
      - 256
      - 256
      vf:
      - 64
      - 64
    log_std_init: -3.0
    activation_fn: tanh
versions:
  python: 3.11.7
  pneumatic_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
simulator_fingerprint: 19e14a83f02448c3
