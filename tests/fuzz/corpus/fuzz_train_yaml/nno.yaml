# The recipe of data/policies/nno_potential.pt (data/train/nno_potential.yaml, shipped as nno.pt before).
# Table I values where the paper gives them; departures are marked [2-core] and explained there.
algo: nno
nno_k: 5                    # nearest entities kept (SPEC [choice])
sensing_range: 1.5          # m [2-core]: fewer, nearer entities per UAV (paper/SPEC default 3 m)
init_log_std: -2.0          # std 0.14 m/s^2 after cloning, so PPO explores near the expert
episodes_per_iteration: 8
epochs: 4
minibatch: 256              # [2-core] Table I: 64
learning_rate: 0.0001
adam_beta1: 0.9
adam_beta2: 0.999
gamma: 0.99
gae_lambda: 0.95
clip: 0.2
entropy_coef: 0.01
value_coef: 0.5
max_grad_norm: 0.5
reward_scale: 0.01
threads: 1
checkpoint_every: 1
snapshot_every: 5          # policy snapshots for selection on validation episodes (seed 2)
bc_epochs: 20
bc_minibatch: 512
bc_learning_rate: 0.001
dagger_rounds: 6            # then DAgger with the potential expert (--expert potential)
dagger_episodes: 40
dagger_epochs: 6
dagger_beta: 0.5
critic_warmup_iterations: 5
freeze_normalizer: true     # statistics of the expert's states, fixed after cloning
# PPO knobs added after this policy was trained, set to what it was trained with:
normalize_returns: false
bootstrap_timeouts: false
target_kl: 0
