# SAC hyperparameters keyed by env id (rl-baselines3-zoo layout); see ppo.yml for runner keys.
# Residual SAC on the tuned cascade baseline (pneumatic_gym/rl/residual.py); stand-alone: pneumatic_gym/rl/configs/pure/.
ServoPneumatic-v0:
  n_envs: 8
  total_timesteps: 1_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  env_kwargs: {randomize: true, air_weight: 0.05, action_rate_weight: 0.05, tracking_kernel_weight: 0.5,
               tracking_kernel_scale: 0.002}
  eval_env_kwargs: {}
  residual: {base: cascade, scale: 0.3}
  learning_rate: 3.0e-4
  buffer_size: 300_000
  batch_size: 256
  learning_starts: 10_000
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.005
  # a small initial temperature: the residual starts near zero, at the baseline's performance
  ent_coef: auto_0.01
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: {net_arch: [128, 128], log_std_init: -3.0}

ServoPneumaticForce-v0:
  n_envs: 8
  total_timesteps: 1_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  env_kwargs: {randomize: true, air_weight: 0.05, action_rate_weight: 0.05, tracking_kernel_weight: 0.5,
               tracking_kernel_scale: 0.5}
  eval_env_kwargs: {}
  residual: {base: cascade, scale: 0.3}
  learning_rate: 3.0e-4
  buffer_size: 300_000
  batch_size: 256
  learning_starts: 10_000
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: {net_arch: [128, 128], log_std_init: -3.0}
