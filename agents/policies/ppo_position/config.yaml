args:
  algo: ppo
  env_id: ServoPneumatic-v0
  name: ppo_position
  runs_dir: runs
  resume: null
  seed: 1
  total_timesteps: 8000000
  n_envs: null
  config_dir: null
  eval_freq: 1000000
  eval_episodes: 4
  checkpoint_freq: 1000000
  torch_threads: 1
  progress_bar: false
hyperparams:
  n_envs: 64
  total_timesteps: 8000000
  policy: MlpPolicy
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
  env_kwargs:
    randomize: true
    air_weight: 0.02
  eval_env_kwargs: {}
  learning_rate: 0.0003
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
created: '2026-12-14T01:08:51'
provenance: '`python train.py --algo ppo --name ppo_pos_final --total-timesteps 8000000
  --eval-freq 1000000 --checkpoint-freq 1000000 --progress-bar false` with configs/ppo.yml
  as committed (seed 1, PPO + gSDE, 64 envs of ServoPneumatic-v0 with domain randomization,
  serial batch kernel): 8,000,000 env steps, 3 min 53 s wall on this 2-core machine
  (one process, 1 torch thread; the PID tuner ran on the other core). model.zip is
  the final model, vecnormalize.pkl its observation statistics.'
