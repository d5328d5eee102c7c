# The paper's evaluation setup (section IV-A, Table I; SPEC section 2): 6 UAVs, 4 NCEs.
# Units: metres, seconds. Paths are relative to this file.
name: paper
vertiport: ../vertiport.yaml
seed: 1                  # default episode seed; `vertiport run --seed` overrides it
dt: 0.1                  # s, 10 Hz
horizon_steps: 500       # 50 s
airspace: {lo: [-5.0, -5.0, 0.0], hi: [5.0, 5.0, 5.0]}
uav:
  count: 6
  radius: 0.1
  v_max: 1.0             # m/s
  a_max: 1.0             # m/s^2
  landing_probability: 0.5
nce:
  count: 4
  radius: 0.25
  speed: 0.1             # m/s, random waypoint model
delta: 0.1               # collision margin [choice: the authors' prototype]
eps_dis: 0.1             # success distance
eps_spd: 0.2             # success speed [choice: the paper gives no value]
sensing_range: 3.0       # surface distance of observed entities [choice]
reward: {success: 100, collision: -100, boundary: -100, limit: -1, step: -2, progress: 1,
         unit: second}     # limit, step, progress per second (x dt): Fig. 5 reading, README
link: {latency_ms: 0, jitter_ms: 0, loss: 0}   # ideal edge link (the bench sweeps it)
