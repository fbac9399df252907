args:
  algo: ppo
  env_id: ServoPneumaticForce-v0
  name: resforce24_s1
  runs_dir: /tmp/runs
  resume: null
  seed: 1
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
    tracking_kernel_scale: 0.5
  eval_env_kwargs: {}
  residual:
    base: cascade
    scale: 0.15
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
created: '2026-12-17T22:15:41'
