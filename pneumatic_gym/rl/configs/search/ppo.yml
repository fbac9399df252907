# Search space of `python -m pneumatic_gym.rl.hpsearch --algo ppo` (Ray Tune + Optuna's TPE sampler,
# ASHA early stopping; pneumatic_gym/rl/hpsearch.py, docs/distributed.md), keyed by env id.
#   base:        the config every sample modifies (pneumatic_gym/rl/configs/<algo>.yml format; relative to this file)
#   budget:      env steps per trial, and between two validation reports (one ASHA rung each)
#   validation:  episodes of the training distribution on reset seeds seed .. seed+episodes-1,
#                disjoint from the training draws and from the benchmark suite
#   scheduler:   asha (grace_period, reduction_factor in reports) or median (grace_period)
#   space:       field (dotted keys reach into mappings) -> {loguniform|uniform: [lo, hi]},
#                {randint: [lo, hi)} or {choice: [a, b, ...]}
# The objective is the mean ITAE over the validation episodes [m s^2 or N s^2], minimised.
ServoPneumatic-v0:
  base: ../ppo.yml
  num_samples: 16
  budget: {total_timesteps: 2_000_000, report_every: 250_000}
  validation: {seed: 5000, episodes: 48}
  scheduler: {name: asha, grace_period: 2, reduction_factor: 2}
  space:
    learning_rate: {loguniform: [3.0e-5, 1.0e-3]}
    n_epochs: {randint: [3, 11]}
    gae_lambda: {uniform: [0.9, 0.99]}
    clip_range: {choice: [0.1, 0.2, 0.3]}
    residual.scale: {uniform: [0.05, 0.3]}
    env_kwargs.tracking_kernel_weight: {uniform: [0.5, 0.95]}

ServoPneumaticForce-v0:
  base: ../ppo.yml
  num_samples: 16
  budget: {total_timesteps: 2_000_000, report_every: 250_000}
  validation: {seed: 5000, episodes: 48}
  scheduler: {name: asha, grace_period: 2, reduction_factor: 2}
  space:
    learning_rate: {loguniform: [3.0e-5, 1.0e-3]}
    n_epochs: {randint: [3, 11]}
    gae_lambda: {uniform: [0.9, 0.99]}
    residual.scale: {uniform: [0.05, 0.3]}
    env_kwargs.tracking_kernel_scale: {loguniform: [0.2, 2.0]}
