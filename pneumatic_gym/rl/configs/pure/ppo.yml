# Stand-alone PPO (no baseline underneath): the configs of the policies shipped in v0.1.
# Runner keys as in ../ppo.yml; everything else goes to stable_baselines3.PPO(...).
ServoPneumatic-v0:
  n_envs: 64  # serial batch kernel (pneumatic_gym/rl/training.py): ~7k env steps/s with PPO on one core
  total_timesteps: 2_600_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  # air_weight 0.02: the PID's air rate (~2e-7 kg/step) costs 0.04/step, about a 5 mm error
  env_kwargs: {randomize: true, air_weight: 0.02}
  eval_env_kwargs: {}
  learning_rate: 3.0e-4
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
  # 32 steps (32 ms) explores. Without it (trial 2) PPO stayed at the valves-shut policy.
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}

ServoPneumaticForce-v0:
  n_envs: 64
  total_timesteps: 3_000_000
  policy: MlpPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  env_kwargs: {randomize: true, air_weight: 0.02}
  eval_env_kwargs: {}
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  # gSDE as for the position task (not yet trained on this task)
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}
