# Verifies: single-particle terminal velocity (PHYSICS.md 5.1) through the whole coupled solver.
# One 1 mm glass sphere in an 8 x 8 mm column one gas cell across (8 mm cells, free-slip gas
# walls, eps_cell = 0.999), gas blowing up at U = eps_cell * w_t(eps_cell): a correct drag law
# and coupling keep the particle hovering with slip |u_gas - v| = w_t(eps_cell) and fluid
# force / weight = 1 (a drag error of 1 % moves it by ~1 cm/s and it lands on the floor).
# tests/verification/test_e2e_coupled.py (test `terminal`) sets gas.drag, the diameter, the
# column width and phases.0.inlet_velocity, and computes w_t(eps) by solving the drag balance.
# No contacts happen (the particle never touches a wall), so dt is limited only by the gas
# coupling; Young's modulus is reduced to 1e4 Pa so that `ccdm check` is quiet at dt = 1e-4 s.
name: verification-terminal-velocity
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.008, 0.008, 0.08]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e4, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: p, diameter: 0.001, count: 1, material: glass}
insertion:
  method: random
  region: {lo: [0.003, 0.003, 0.035], hi: [0.005, 0.005, 0.037]}
  seed: 1
time:
  dt: 1.0e-4
gas:
  density: 1.205
  viscosity: 1.8e-5
  cells: [1, 1, 10]
  formulation: B
  drag: di-felice
  walls: free-slip
phases:
  - {name: hover, duration: 1.5, inlet_velocity: 5.9}
output:
  timeseries_every: 1.0e-2
  snapshot_every: 0.5
  checkpoint_every: 0
  lacey: {cells: [1, 1, 2], min_particles: 1}
  profile: {layers: 2}
