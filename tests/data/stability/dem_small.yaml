# Small DEM-only bed for the robustness/restart tests (tests/stability): 300 glass beads of
# 1 mm settling in a 10 x 5 x 30 mm box, Hertz-Mindlin with friction (contact history matters).
name: stab-dem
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
phases:
  - {name: settle, duration: 0.03, gas: off}
output:
  timeseries_every: 1.0e-3
  snapshot_every: 0.01
  checkpoint_every: 0
  lacey: {cells: [2, 1, 3], min_particles: 5}
  profile: {layers: 5}
