# Federated client 3: a busy pad, 8 UAVs (one per pad), over a 100 ms edge link.
# The paper's world (data/scenarios/paper.yaml) with the changes marked [world].
# Units: metres, seconds. Paths are relative to this file.
name: busy
vertiport: ../../vertiport.yaml
seed: 1                  # default episode seed; `vertiport run --seed` overrides it
dt: 0.1                  # s, 10 Hz
horizon_steps: 500       # 50 s
airspace: {lo: [-5.0, -5.0, 0.0], hi: [5.0, 5.0, 5.0]}
uav:
  count: 8               # [world]
  radius: 0.1
  v_max: 1.0             # m/s
  a_max: 1.0             # m/s^2
  landing_probability: 0.5
nce:
  count: 4
  radius: 0.25
  speed: 0.10            # m/s, random waypoint model
delta: 0.1               # collision margin [choice: the authors' prototype]
eps_dis: 0.1             # success distance
eps_spd: 0.2             # success speed [choice: the paper gives no value]
sensing_range: 3.0       # surface distance of observed entities [choice]
reward: {success: 100, collision: -100, boundary: -100, limit: -1, step: -2, progress: 1,
         unit: second}     # limit, step, progress per second (x dt): Fig. 5 reading, README
link: {latency_ms: 100, jitter_ms: 0, loss: 0}   # [world] the UAVs' edge link
