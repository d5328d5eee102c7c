# FedAvg across three heterogeneous vertiport edge servers (README, "Federated training").
# Each client learns on its own world from its own expert; the held-out world is flown by the
# global model only. Paths are relative to this file.
train_config: dream_dagger.yaml
algo: dream
seed: 1                     # global init, client selection, update-loss draws
rounds: 10
local_iterations: 1         # one DAgger round per client per round
local_training: dagger
weighting: samples          # FedAvg: by the states each client labelled this round
participation: 1.0
deadline_s: 30.0            # an update arriving later is left out of the round
validation_episodes: 10
validation_seed: 2
held_out: worlds/held_out.yaml
clients:
  # compute_rate: labelled states per second an edge server's round takes (simulated time);
  # link: the server's backhaul to the aggregating vertiport (latency one way, loss per update).
  - {name: crowded, scenario: worlds/crowded.yaml, seed: 101, expert: potential, compute_rate: 2000,
     link: {latency_ms: 20, bandwidth_mbps: 20, loss: 0.0}}
  - {name: fast, scenario: worlds/fast.yaml, seed: 102, expert: potential, compute_rate: 2000,
     link: {latency_ms: 50, bandwidth_mbps: 5, loss: 0.1}}
  - {name: busy, scenario: worlds/busy.yaml, seed: 103, expert: potential, compute_rate: 2000,
     link: {latency_ms: 100, bandwidth_mbps: 2, loss: 0.0}}
