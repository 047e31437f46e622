# Initially overlapping particles from an insertion file (tests/stability/test_extreme_geometry.py):
# overlap.csv holds 20 pairs of 1 mm glass beads, pair k overlapping by (2 + 13 k/19) % of the
# diameter (2 % .. 15 %), in a 20 x 10 x 20 mm box.
name: stab-overlap
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.02, 0.01, 0.02]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: beads, diameter: 0.001, material: glass}
insertion: {method: file, file: overlap.csv}
time:
  dt: 2.5e-6
phases:
  - {name: push, duration: 0.002, gas: off}
output:
  timeseries_every: 2.5e-6
  snapshot_every: 0.001
  checkpoint_every: 0
  lacey: {cells: [2, 1, 2], min_particles: 5}
  profile: {layers: 4}
