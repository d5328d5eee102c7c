# NNO from random initialisation: PPO-GAE alone, no demonstrations, no expert,
# with a reverse curriculum over the start distance. Table I values where the paper gives
# them; departures are marked [2-core], [PPO] or [curriculum] and explained in the README
# ("PPO from scratch").
algo: nno
nno_k: 5                    # nearest entities kept (SPEC [choice])
sensing_range: 1.5          # m [2-core]: fewer, nearer entities per UAV (paper/SPEC default 3 m)
init_log_std: -1.0          # [PPO] std 0.37 m/s^2 (a_max is 1): the success bonus, not noise, drives learning
episodes_per_iteration: 16  # [PPO] 96 missions per rollout
epochs: 4
minibatch: 512              # [2-core] Table I: 64 (larger GEMMs, fewer steps per rollout)
learning_rate: 0.001        # [PPO] Table I gives none; the earlier recipe had 3e-4 (CleanRL)
lr_schedule: linear
lr_final_fraction: 0.1
adam_beta1: 0.9
adam_beta2: 0.999
gamma: 0.99
gae_lambda: 0.95
clip: 0.2
entropy_coef: 0.0           # [PPO] Table I: 0.01, which drove the std to its 1.65 bound
value_coef: 0.5
max_grad_norm: 0.5
reward_scale: 1.0
normalize_returns: true     # [PPO] rewards divided by the running std of the return
reward_clip: 10
bootstrap_timeouts: true    # [PPO] the horizon is not part of the observed state
target_kl: 0.02             # [PPO] epochs stop early past this KL
log_std_min: -3.0
log_std_max: 0.5
threads: 1
checkpoint_every: 5
snapshot_every: 25
# [curriculum] Rollout missions start within 0.5 m of their destination; the radius grows
# 1.25x after each iteration with >= 50 % success, and past 5 m the rollouts fly the
# scenario's own missions (validation and evaluation always do).
curriculum_radius: 0.5
curriculum_growth: 1.25
curriculum_success: 0.5
curriculum_full_radius: 5.0
