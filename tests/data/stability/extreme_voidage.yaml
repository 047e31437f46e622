# Extreme voidage (tests/stability/test_extreme_voidage.py): a packed corner (rock salt: 1 mm glass
# beads on an FCC lattice, 0.4 mm fines in its octahedral holes; 5 x 5 x 5 mm at the origin), six
# 1 mm beads exactly on gas-cell faces, edges and a
# four-cell corner, one bead alone in cell (3, 0, 9), every other cell empty; 4 x 1 x 12 gas
# cells of 2.5 x 5 x 2.5 mm; 300 steps of fluidization at 0.6 m/s.
name: stab-extreme-voidage
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.01, 0.005, 0.03]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: beads, diameter: 0.001, material: glass}
  - {name: fines, diameter: 0.0004, material: glass}
insertion: {method: file, file: extreme_voidage.csv}
time:
  dt: 1.0e-6
gas:
  cells: [4, 1, 12]
  formulation: B
  drag: di-felice
phases:
  - {name: fluidize, duration: 0.0003, inlet_velocity: 0.6}
output:
  timeseries_every: 5.0e-5
  snapshot_every: 0.0003
  checkpoint_every: 0
  lacey: {cells: [2, 1, 3], min_particles: 5}
  profile: {layers: 5}
