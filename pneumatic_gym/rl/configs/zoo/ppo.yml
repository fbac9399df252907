# pneumatic_gym/rl/configs/ppo.yml in rl-baselines3-zoo's own format, for
#   python -m rl_zoo3.train --algo ppo --env ServoPneumatic-v0 --gym-packages pneumatic_gym \
#       -conf pneumatic_gym/rl/configs/zoo/ppo.yml
# The zoo names the budget n_timesteps, takes normalize and policy_kwargs as Python strings
# (activation_fn a torch class) and has no eval_env_kwargs (evaluation uses env_kwargs).
# Stand-alone PPO (the zoo has no residual-on-a-baseline mode, which pneumatic_gym/rl/configs/ppo.yml may use),
# with the settings of the shipped PPO runs; the zoo steps gym.make envs in a DummyVecEnv, slower
# than train.py's native batch. tests/test_zoo_minari.py trains a tiny run with this file.
ServoPneumatic-v0:
  n_envs: 64
  n_timesteps: 2600000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True, clip_obs=10.0)"
  env_kwargs: {randomize: true, air_weight: 0.02}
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
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"

ServoPneumaticForce-v0:
  n_envs: 64
  n_timesteps: 3000000
  policy: MlpPolicy
  normalize: "dict(norm_obs=True, norm_reward=True, clip_obs=10.0)"
  env_kwargs: {randomize: true, air_weight: 0.02}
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
  use_sde: true
  sde_sample_freq: 32
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"
