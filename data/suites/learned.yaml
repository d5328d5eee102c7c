# The learned policies head to head (README, "PPO that learns"): the shipped
# policies (DAgger from the CBF-wrapped expert + PPO), their starting points (cloning + DAgger +
# PPO from `potential`), the density-trained pairs and the from-scratch PPO policies, on
# the paper scenario and on the grid of the paper's Fig. 7 (UAVs 4-8 at 4 NCEs; NCEs 0-16 at 6
# UAVs), 100 episodes of seed 1 in every cell, no safety layer. Paths are relative to this file.
scenario: ../scenarios/paper.yaml
episodes: 100
sweep_episodes: 100
seed: 1
controllers:
  - {controller: "dream:../policies/dream.pt"}
  - {controller: "dream:../policies/dream_density.pt"}
  - {controller: "nno:../policies/nno.pt"}
  - {controller: "nno:../policies/nno_density.pt"}
  - {controller: "dream:../policies/dream_potential.pt"}  # the DAgger students of potential (shipped before)
  - {controller: "nno:../policies/nno_potential.pt"}
  - {controller: "dream:../policies/probes/dream_density_potential.pt"}  # density with the bare expert (shipped before)
  - {controller: "nno:../policies/probes/nno_density_potential.pt"}
  - {controller: "dream:../policies/dream_scratch.pt"}
  - {controller: "nno:../policies/nno_scratch.pt"}
  # Probes (data/policies/probes/), base cell only: the shipped recipes at 4e6 steps (shipped
  # before), DREAM's other seeds at 8e6; the shipped recipes with the other
  # training seeds (DREAM seed 11 at 4e6 was shipped before those); with the paper's 3 m sensing range; NNO
  # without the presence flag (shipped before); in the world frame (canonical_frame off) at 4e6 and at 2e6 steps (shipped
  # before); the same recipes with a 5e6-step budget and the learning rate annealed over all
  # of it; and the earlier recipes (Table I's entropy 0.01, learning rate 3e-4) at 5e6 and 2e6.
  - {controller: "dream:../policies/probes/dream_dagger_cbf.pt", sweeps: false}  # the runs of dream.pt / nno.pt after DAgger, before PPO moved the actor
  - {controller: "nno:../policies/probes/nno_dagger_cbf.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_density_ppo_only.pt", sweeps: false}  # density without DAgger
  - {controller: "dream:../policies/probes/dream_scratch_4M.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_4M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_seed11_8M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_seed1_8M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_seed31_8M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_seed1.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_seed11.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_seed31.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_sensing3.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_no_presence.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_presence_sensing3.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_seed1.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_world.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_world_seed11.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_world.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_world_2M.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_world_2M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_fast_5M.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_fast_5M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_table1_5M.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_table1_5M.pt", sweeps: false}
  - {controller: "dream:../policies/probes/dream_scratch_curriculum_2M.pt", sweeps: false}
  - {controller: "nno:../policies/probes/nno_scratch_2M.pt", sweeps: false}
  - {controller: potential}
sweeps:
  uav.count: [4, 5, 6, 7, 8]
  nce.count: [0, 2, 4, 8, 16]
