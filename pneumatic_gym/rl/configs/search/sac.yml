# Search space of `python -m pneumatic_gym.rl.hpsearch --algo sac`; the keys are documented in ppo.yml.
# The objective is the mean ITAE over the validation episodes [m s^2 or N s^2], minimised.
ServoPneumatic-v0:
  base: ../sac.yml
  num_samples: 12
  budget: {total_timesteps: 400_000, report_every: 50_000}
  validation: {seed: 5000, episodes: 48}
  scheduler: {name: asha, grace_period: 2, reduction_factor: 2}
  space:
    learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
    tau: {loguniform: [0.002, 0.02]}
    gradient_steps: {randint: [1, 9]}
    batch_size: {choice: [128, 256, 512]}
    residual.scale: {uniform: [0.1, 0.5]}

ServoPneumaticForce-v0:
  base: ../sac.yml
  num_samples: 12
  budget: {total_timesteps: 400_000, report_every: 50_000}
  validation: {seed: 5000, episodes: 48}
  scheduler: {name: asha, grace_period: 2, reduction_factor: 2}
  space:
    learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
    tau: {loguniform: [0.002, 0.02]}
    gradient_steps: {randint: [1, 9]}
    residual.scale: {uniform: [0.1, 0.5]}
