args:
  algo: ppo
  env_id: ServoPneumaticForce-v0
  name: dagger_force_s3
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
  workers: 1
  validation_episodes: 48
  iterations_done: 4
hyperparams:
  env_kwargs:
    randomize: true
  residual:
    base: cascade
    scale: 0.5
    gains:
      omega_rad_s: 40.0
      zeta: 1.0
      ki_n_per_m_s: 10000.0
      stiffness_n_per_m: 300.0
      force_bw_1_per_s: 80.69379413942528
      preview_lead_s: 0.03680776518364918
      prefilter_rad_s: 28.52086154188058
      friction_comp: 0.07655170681329908
      friction_time_s: 0.05
      mean_pressure_frac: 0.5977767083588806
      mean_pressure_bw_1_per_s: 20.0
      spool_lead_s: 0.004892285548314306
      mass_init_kg: 0.3
      rls_forgetting: 0.998
      friction_speed_m_per_s: 0.01
      velocity_filter_s: 0.003
      deadband_ramp: 0.005
      force_kp: 0.05950629027638946
      force_ki_1_per_s: 39.3537303440651
      approach_speed_m_per_s: 0.270158670675892
      force_kv_1_per_s: 84.41593158926959
      friction_force_scale_n: 0.5
      approach_push: 1.0
    base_fingerprint: 6ec4e0f4e23410a3
    gate: 10.0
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
