# DEM step sweep (tests/stability/test_dt_sweep.py): 10 glass beads of 1 mm already in contact
# range: 4 moving down onto the floor at 1 m/s (0.02 mm gap) and 3 head-on pairs closing at
# 1 m/s (0.02 mm gap), so every step size meets a collision within its first steps.
name: stab-dt-sweep
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.016, 0.01, 0.01]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: beads, diameter: 0.001, material: glass}
insertion: {method: file, file: dt_sweep.csv}
time:
  dt: 1.0e-6
phases:
  - {name: collide, duration: 1.0e-3, gas: off}
output:
  timeseries_every: 1.0e-6
  snapshot_every: 0
  checkpoint_every: 0
  lacey: {cells: [2, 1, 2], min_particles: 5}
  profile: {layers: 4}
