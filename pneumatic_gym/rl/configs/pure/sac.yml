# Stand-alone SAC (no baseline underneath), keyed by env id; see ../ppo.yml for runner keys.
ServoPneumatic-v0:
  n_envs: 8
  total_timesteps: 1_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  env_kwargs: {randomize: true}
  eval_env_kwargs: {}
  learning_rate: 3.0e-4
  buffer_size: 300_000
  batch_size: 256
  learning_starts: 10_000
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.005
  ent_coef: auto
  policy_kwargs: {net_arch: [128, 128]}

ServoPneumaticForce-v0:
  n_envs: 8
  total_timesteps: 1_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
  env_kwargs: {randomize: true}
  eval_env_kwargs: {}
  learning_rate: 3.0e-4
  buffer_size: 300_000
  batch_size: 256
  learning_starts: 10_000
  train_freq: 8
  gradient_steps: 4
  gamma: 0.99
  tau: 0.005
  ent_coef: auto
  policy_kwargs: {net_arch: [128, 128]}
