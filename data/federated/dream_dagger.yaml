# Training config of the federation experiment (data/federated/three_vertiports.yaml): the
# DREAM architecture of data/train/dream_potential.yaml, learning by DAgger rounds with each vertiport's
# `potential` expert (local_training: dagger). Round 1 flies the expert (beta 1), then the
# policy takes over, the expert's action taken with probability halved every round.
algo: dream
pooling: mean
sensing_range: 1.5          # as data/train/dream_potential.yaml
init_log_std: -2.0
bc_minibatch: 512
bc_learning_rate: 0.001
dagger_episodes: 20         # per client per round: 120-160 missions
dagger_epochs: 6            # refits per round on all the client's data so far
dagger_beta: 1.0
freeze_normalizer: false    # the input statistics follow the labelled states (merged by FedAvg)
threads: 1
