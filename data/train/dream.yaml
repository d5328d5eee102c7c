# The shipped DREAM (data/policies/dream.pt, and dream_density.pt from the same run;
# docs/training.md "Shipped policies"). From the DAgger student of `potential`
# (`--init data/policies/dream_potential.pt`, recipe data/train/dream_potential.yaml), with
# `--expert potential --expert-safety cbf`: 6 DAgger rounds in drawn worlds (4-8 UAVs, 0-16 NCEs)
# labelled by `potential` wrapped in the CBF safety layer (full state, layer sensing 3 m; the
# student sees only its own 1.5 m), then PPO fine-tuning in drawn worlds. The PPO part is
# data/train/dream_finetune.yaml with a learning rate 5e-5 instead of 3e-5 (new worlds). The same
# with the bare `potential` expert: data/policies/probes/dream_density_potential.yaml.
algo: dream
pooling: mean
sensing_range: 1.5
init_log_std: -2.0          # std 0.14 m/s^2: explore near the policy
log_std_min: -3.0
log_std_max: -1.0
episodes_per_iteration: 16  # 96 missions per rollout: less noisy advantages near 97 % success
epochs: 4
minibatch: 512              # [2-core] Table I: 64
learning_rate: 0.00005      # [PPO] 20x below the from-scratch rate (1e-3)
lr_schedule: linear
lr_final_fraction: 0.1
gamma: 0.99
gae_lambda: 0.95
clip: 0.2
entropy_coef: 0.0           # [PPO] Table I 0.01: no push to widen the noise of a trained policy
value_coef: 0.5
max_grad_norm: 0.5
reward_scale: 1.0
normalize_returns: true
bootstrap_timeouts: true
target_kl: 0.01
critic_warmup_iterations: 10  # the value head learns the new reward before the actor moves
freeze_normalizer: true     # the input statistics the actor was fitted to (DAgger and PPO)
threads: 1
checkpoint_every: 5
snapshot_every: 10
uavs_min: 4
uavs_max: 8
nces_min: 0
nces_max: 16
dagger_rounds: 6            # labelled by the expert in the drawn worlds, before PPO (beta halved per round)
dagger_episodes: 40
dagger_epochs: 6
dagger_beta: 0.5
bc_minibatch: 512           # the refit after each DAgger round
bc_learning_rate: 0.001
