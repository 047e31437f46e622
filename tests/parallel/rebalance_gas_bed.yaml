# Load-balance test bed with the gas on (tests/parallel/test_parallel_rebalance.py --gas): the
# bed of rebalance_bed.yaml (1200 beads of 1 mm inserted above z = 20 mm of a 20 x 5 x 45 mm
# box, falling onto its floor at g = 40 m/s^2) falls through gas blown in from the floor at
# 0.2 m/s (below minimum fluidization: the bed settles), 10 x 1 x 15 gas cells of 2 x 5 x 3 mm.
# The partition made at insertion puts the particles on the ranks of the upper cells; once they
# have fallen those ranks hold gas cells only, and the run must repartition, moving the gas
# state with the cells.
name: rebalance-gas-bed
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.02, 0.005, 0.045]
  gravity: [0.0, 0.0, -40.0]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e7, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: beads, diameter: 0.001, count: 1200, material: glass}
insertion: {method: random, seed: 5, region: {lo: [0.0, 0.0, 0.02], hi: [0.02, 0.005, 0.045]}}
time:
  dt: 5.0e-6
gas:
  density: 1.205
  viscosity: 1.8e-5
  cells: [10, 1, 15]
  formulation: B
  drag: di-felice
  coupling_interval: 4
phases:
  - {name: fall, duration: 0.025, inlet_velocity: 0.2}
output:
  timeseries_every: 1.0e-3
  snapshot_every: 0.025
  checkpoint_every: 0
  lacey: {cells: [2, 1, 3], min_particles: 5}
  profile: {layers: 5}
parallel: {rebalance_threshold: 1.2, rebalance_every: 20, rebalance_measure: particles}
