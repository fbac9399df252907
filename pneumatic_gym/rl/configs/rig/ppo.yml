# Residual PPO trained on the rig distribution (benchmark v2, docs/results.md#rig-suite): the
# shipped residual recipe of ../ppo.yml, unchanged but for the plant and the baseline under it.
# env_kwargs nominal_params/ranges "rig": randomized plants around the rig preset with every
# rig-physics field drawn (the distribution cascade_rig and pid_rig were tuned on); the residual
# sits on cascade_rig, built on the rig preset. 10 M env steps (position) and 6 M (force), not
# 24 M: six runs (3 seeds x 2 tasks) had to share this 2-core machine in one session, and a rig
# env step costs about twice a v1 one (tube, ISO 6358 valves, coil and sensor lag);
# docs/training.md gives the times.
ServoPneumatic-v0:
  n_envs: 64
  total_timesteps: 10_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs: {randomize: true, nominal_params: rig, ranges: rig, air_weight: 0.1, action_rate_weight: 0.02,
               tracking_kernel_weight: 0.8, tracking_kernel_scale: 0.002}
  eval_env_kwargs: {}
  residual: {base: cascade_rig, scale: 0.15}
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

ServoPneumaticForce-v0:
  n_envs: 64
  total_timesteps: 6_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs: {randomize: true, nominal_params: rig, ranges: rig, air_weight: 0.1, action_rate_weight: 0.02,
               tracking_kernel_weight: 0.8, tracking_kernel_scale: 0.5}
  eval_env_kwargs: {}
  residual: {base: cascade_rig, scale: 0.15}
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
