# Verifies: plane Poiseuille flow through the whole solver, the gas alone (PHYSICS.md 5.6; the
# library-level test gas_channel drives a periodic channel by a pressure gradient instead).
# Air enters a 10 mm wide channel between two no-slip walls (x) with a uniform 0.05 m/s and
# leaves at the top (z, fixed pressure); the channel is one cell deep in y (quasi-2D: no gas
# shear along y). Re = U W / nu = 33, entrance length ~0.05 Re W = 17 mm; after 8 s (12 times
# the slowest viscous decay time W^2 / (pi^2 nu) = 0.68 s) the profile between 50 and 80 mm
# is the parabola u_z(x) = 1.5 U (1 - (2x/W - 1)^2). tools/workprec.py (problem `poiseuille`)
# measures the relative L2 error of the cell-centre profile there against the parabola at the
# cell centres: second order in the cell size. No particles (a species with count 0): the
# time step is the gas step; the contact-time warnings of `ccdm check` concern no particle.
name: verification-poiseuille-channel
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.01, 0.002, 0.1]
  gravity: [0.0, 0.0, 0.0]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: none, diameter: 0.001, count: 0, material: glass}
time:
  dt: 1.0e-3
gas:
  density: 1.205
  viscosity: 1.8e-5
  cells: [16, 1, 64]
  formulation: B
  drag: di-felice
  walls: no-slip
  solver: {rtol: 1.0e-8}
phases:
  - {name: flow, duration: 8.0, inlet_velocity: 0.05}
output:
  timeseries_every: 0.1
  snapshot_every: 8.0
  checkpoint_every: 0
