args:
  algo: ppo
  env_id: ServoPneumatic-v0
  name: total_timesteps=24000000__seed2
  runs_dir: /tmp/runs/long24s2
  resume: null
  seed: 2
  total_timesteps: null
  n_envs: null
  config_dir: null
  eval_freq: 1000000
  eval_episodes: 4
  checkpoint_freq: 1000000
  torch_threads: 1
  progress_bar: false
  set:
  - total_timesteps=24000000
hyperparams:
  n_envs: 64
  total_timesteps: 24000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
  env_kwargs:
    randomize: true
    air_weight: 0.1
    action_rate_weight: 0.02
    tracking_kernel_weight: 0.8
    tracking_kernel_scale: 0.002
  eval_env_kwargs: {}
  residual:
    base: cascade
    scale: 0.15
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
created: '2026-12-17T19:33:22'
