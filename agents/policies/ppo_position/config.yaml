args:
  algo: ppo
  env_id: ServoPneumatic-v0
  name: ppo_position
  runs_dir: runs
  resume: null
  seed: 1
  total_timesteps: null
  n_envs: null
  config_dir: null
  eval_freq: 500000
  eval_episodes: 4
  checkpoint_freq: 500000
  torch_threads: 1
  progress_bar: false
hyperparams:
  n_envs: 64
  total_timesteps: 2600000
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
physics_fingerprint: 6ec2f2987402d726
created: '2026-12-14T00:58:51'
provenance: 'trial training of issue 4 (third trial; the first two used no gSDE):
  `python train.py --algo ppo --name ppo_pos_trial3 --eval-freq 500000 --eval-episodes
  4 --checkpoint-freq 500000 --progress-bar false` with configs/ppo.yml as committed
  alongside (seed 1), 2,605,056 env steps, 2 min 5 s wall on the shared 2-core
  machine (one process, 1 torch thread). model.zip is the final model; vecnormalize.pkl
  its observation statistics.'
