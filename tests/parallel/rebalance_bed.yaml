# Load-balance test bed (tests/parallel/test_parallel_rebalance.py): 1200 glass beads of 1 mm
# inserted at random in the UPPER half of a 20 x 5 x 45 mm box (above z = 20 mm) and falling onto its floor.
# The initial METIS partition balances the particles where they are inserted; once they have
# fallen, the ranks that own the upper cells are nearly idle (imbalance up to the rank count),
# which the run must detect and repartition. Soft glass (E = 1e7) and g = 40 m/s^2 keep it short.
name: rebalance-bed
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
phases:
  - {name: fall, duration: 0.025, gas: off}
output:
  timeseries_every: 1.0e-3
  snapshot_every: 0.025
  checkpoint_every: 0
  lacey: {cells: [2, 1, 3], min_particles: 5}
  profile: {layers: 5}
parallel: {rebalance_threshold: 1.2, rebalance_every: 20, rebalance_measure: particles}
