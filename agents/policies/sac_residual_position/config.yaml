args:
  algo: sac
  env_id: ServoPneumatic-v0
  name: sac_pos_s1
  runs_dir: /tmp/runs
  resume: null
  seed: 1
  total_timesteps: null
  n_envs: null
  config_dir: null
  eval_freq: 100000
  eval_episodes: 4
  checkpoint_freq: 200000
  torch_threads: 1
  progress_bar: false
hyperparams:
  n_envs: 8
  total_timesteps: 1000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: false
    clip_obs: 10.0
  env_kwargs:
    randomize: true
    air_weight: 0.05
    action_rate_weight: 0.05
    tracking_kernel_weight: 0.5
    tracking_kernel_scale: 0.002
  eval_env_kwargs: {}
  residual:
    base: cascade
    scale: 0.3
    gains:
      omega_rad_s: 34.44690045726667
      zeta: 0.9160231485401927
      ki_n_per_m_s: 7756.550100866363
      stiffness_n_per_m: 419.3474257344407
      force_bw_1_per_s: 85.84875487513028
      preview_lead_s: 0.029543065697682534
      prefilter_rad_s: 69.24686710013879
      friction_comp: 1.1383641754001732
      friction_time_s: 0.05
      mean_pressure_frac: 0.4948728736563318
      mean_pressure_bw_1_per_s: 20.0
      spool_lead_s: 0.0026173343264849305
      mass_init_kg: 0.352380060117748
      rls_forgetting: 0.998
      friction_speed_m_per_s: 0.01
      velocity_filter_s: 0.003
      deadband_ramp: 0.005
      force_kp: 1.0
      force_ki_1_per_s: 20.0
      approach_speed_m_per_s: 0.05
      force_kv_1_per_s: 20.0
    base_fingerprint: bb6c4622ebb215b2
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -3.0
versions:
  python: 3.11.7
  pneumatic_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
simulator_fingerprint: 19e14a83f02448c3
created: '2026-12-15T19:01:58'
