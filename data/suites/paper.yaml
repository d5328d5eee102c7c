# The main job's suite (scripts/run-main.sh; README section "Bench"): the head-to-head rows of
# Table II on the paper scenario, then the density sweeps of Fig. 7 and the edge-latency sweep,
# each axis varied alone around the base scenario (6 UAVs, 4 NCEs, ideal link). Every
# controller flies the same seeded episodes. Paths are relative to this file.
scenario: ../scenarios/paper.yaml
episodes: 100          # per Table II cell: 600 UAV missions
sweep_episodes: 30     # per sweep cell (120-240 missions at 4-8 UAVs); ompl:SST flies 10
seed: 1
# Safety modes, each row on the same episodes; the layer senses what the wrapped controller
# senses (the policies' 1.5 m, the scenario's 3 m for the classical controllers):
#   ipopt                    the paper's projection: next-position constraint alone (b = 0),
#                            the original action when no safe one exists
#   ipopt,braking_decel=0.5  the same with room to brake at 0.5 m/s^2 before contact
#   ipopt,braking_decel=0.5,fallback=brake
#                            and braking when no safe action exists (the best setting on
#                            validation episodes, seed 2: scripts/select-safety-mode.sh)
#   cbf                      discrete-time CBF, h(x+) >= (1 - gamma) h(x), braking-aware barrier
controllers:
  # Table II only (sweeps: false): the rows the sweeps do not need.
  - {controller: straight, sweeps: false}
  - {controller: potential}
  - {controller: potential, safety: ipopt, sweeps: false}
  - {controller: potential, safety: "ipopt,braking_decel=0.5", sweeps: false}
  - {controller: potential, safety: "ipopt,braking_decel=0.5,fallback=brake"}
  - {controller: potential, safety: cbf, sweeps: false}
  - {controller: "dream:../policies/dream.pt"}
  - {controller: "dream:../policies/dream.pt", safety: ipopt}
  - {controller: "dream:../policies/dream.pt", safety: "ipopt,braking_decel=0.5", sweeps: false}
  - {controller: "dream:../policies/dream.pt", safety: "ipopt,braking_decel=0.5,fallback=brake"}
  - {controller: "dream:../policies/dream.pt", safety: cbf, sweeps: false}
  - {controller: "nno:../policies/nno.pt"}
  - {controller: "nno:../policies/nno.pt", safety: ipopt, sweeps: false}
  - {controller: "nno:../policies/nno.pt", safety: "ipopt,braking_decel=0.5", sweeps: false}
  - {controller: "nno:../policies/nno.pt", safety: "ipopt,braking_decel=0.5,fallback=brake"}
  - {controller: "nno:../policies/nno.pt", safety: cbf, sweeps: false}
  - {controller: orca}                 # ORCA (3-D, reciprocal), the field's standard reactive baseline
  - {controller: orca, safety: cbf, sweeps: false}
  - {controller: "ompl:SST", sweep_episodes: 10}   # ~0.3 s per episode: the costliest row
sweeps:
  uav.count: [4, 5, 6, 7, 8]          # Fig. 7, left
  nce.count: [0, 2, 4, 8, 16]         # Fig. 7, right
  link.latency_ms: [0, 50, 100, 150, 200]   # the abstract's 100 ms budget
points:
  # Beyond the paper: the three stresses together.
  - {uav.count: 8, nce.count: 16, link.latency_ms: 100}
