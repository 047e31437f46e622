# Size ratio 10 (tests/stability/test_extreme_geometry.py): 400 glass beads of 0.5 mm with 6 of
# 5 mm settling in a 20 x 12 x 40 mm box; time.dt = 1e-6 s = 0.15 of the Rayleigh time of the
# 0.5 mm beads (6.8e-6 s).
name: stab-ratio10
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.02, 0.012, 0.04]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: fines, diameter: 0.0005, count: 400, material: glass}
  - {name: boulders, diameter: 0.005, count: 6, material: glass}
insertion: {method: random, seed: 5, region: {lo: [0.0, 0.0, 0.0], hi: [0.02, 0.012, 0.02]}}
time:
  dt: 1.0e-6
phases:
  - {name: settle, duration: 0.05, gas: off}
output:
  timeseries_every: 5.0e-4
  snapshot_every: 0.01
  checkpoint_every: 0
  lacey: {cells: [2, 1, 4], min_particles: 5}
  profile: {layers: 5}
