# PPO fine-tuning of the shipped DREAM policy for density (
# `--init data/policies/dream_potential.pt`): every rollout episode draws its world, 4-8 UAVs and 0-16
# NCEs, so the DeepSet sees the set sizes of the paper's Fig. 7. Otherwise
# data/train/dream_finetune.yaml, with a learning rate 1e-4 instead of 3e-5 (new worlds; 5e-5 over 300 000 steps moved
# nothing measurable on validation).
algo: dream
pooling: mean
sensing_range: 1.5
init_log_std: -2.0          # std 0.14 m/s^2: explore near the policy
log_std_min: -3.0
log_std_max: -1.0
episodes_per_iteration: 16  # 96 missions per rollout: less noisy advantages near 97 % success
epochs: 4
minibatch: 512              # [2-core] Table I: 64
learning_rate: 0.0001       # [PPO] 3x below the from-scratch rate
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
freeze_normalizer: true     # the input statistics the actor was fitted to
threads: 1
checkpoint_every: 5
snapshot_every: 10
uavs_min: 4
uavs_max: 8
nces_min: 0
nces_max: 16
