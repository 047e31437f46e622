# Small gas-particle bed for the robustness/restart tests (tests/stability): 300 glass beads
# of 1 mm in a quasi-2D 10 x 5 x 30 mm box, 4 x 1 x 12 gas cells, a settle then a short
# fluidization at 1.0 m/s (model B, Di Felice).
name: stab-gas
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.01, 0.005, 0.03]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: beads, diameter: 0.001, count: 300, material: glass}
insertion: {method: random, seed: 3, region: {lo: [0.0, 0.0, 0.0], hi: [0.01, 0.005, 0.012]}}
time:
  dt: 2.5e-6
gas:
  cells: [4, 1, 12]
  formulation: B
  drag: di-felice
phases:
  - {name: settle, duration: 0.02, gas: off}
  - {name: fluidize, duration: 0.002, inlet_velocity: 1.0}
output:
  timeseries_every: 5.0e-4
  snapshot_every: 0.011
  checkpoint_every: 0
  lacey: {cells: [2, 1, 3], min_particles: 5}
  profile: {layers: 5}
