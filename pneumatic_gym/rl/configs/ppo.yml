# PPO hyperparameters keyed by env id (rl-baselines3-zoo layout). Runner keys: n_envs,
# total_timesteps, policy, normalize, env_kwargs, eval_env_kwargs, residual; everything else
# goes to stable_baselines3.PPO(...). Control step 1 ms: gamma 0.99 looks ~0.1 s ahead.
# These are the shipped policies' configs: residual PPO on the tuned cascade baseline
# (pneumatic_gym/rl/residual.py). Stand-alone policies (no baseline underneath): pneumatic_gym/rl/configs/pure/.
ServoPneumatic-v0:
  n_envs: 64  # serial batch kernel (pneumatic_gym/rl/training.py)
  # 24 M, not 8 M: on validation episodes the three seeds' ITAE falls 5-15 % from 8 M to 24 M
  # (docs/experiment-log.md); 31-44 min a run with two or three sharing this 2-core machine
  total_timesteps: 24_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  # 80 % of the tracking weight on exp(-|e| / 2 mm): the linear term alone is flat at the mm
  # scale; air 0.1 keeps the correction frugal. Trial A (kernel 0.5, air 0.05, rate 0.05,
  # scale 0.3, 8 M steps) tracked worse than the cascade alone and drew 1.7x its air on
  # validation episodes; this config (B) tracks better (docs/experiment-log.md)
  env_kwargs: {randomize: true, air_weight: 0.1, action_rate_weight: 0.02, tracking_kernel_weight: 0.8,
               tracking_kernel_scale: 0.002}
  eval_env_kwargs: {}
  # the env gets clip(a_cascade + 0.15 a_policy): train.py freezes the cascade's tuned gains
  # into the run's config.yaml
  residual: {base: cascade, scale: 0.15}
  learning_rate: 1.0e-4
  n_steps: 256
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  # gSDE: white action noise at 1 kHz is filtered away by the slow spools; noise held for
  # 32 steps (32 ms) explores
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}

ServoPneumaticForce-v0:
  n_envs: 64
  # 24 M, not 8 M: on validation episodes ITAE falls 16-33 % from 8 M to 24 M and only then
  # beats the stand-alone ppo_force in RMSE too (docs/experiment-log.md); 38 min a run, three sharing
  total_timesteps: 24_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  # the position task's config B with the kernel at 0.5 N (stick-slip of the seal holds the
  # force inside a band of newtons)
  env_kwargs: {randomize: true, air_weight: 0.1, action_rate_weight: 0.02, tracking_kernel_weight: 0.8,
               tracking_kernel_scale: 0.5}
  eval_env_kwargs: {}
  residual: {base: cascade, scale: 0.15}
  learning_rate: 1.0e-4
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
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}
