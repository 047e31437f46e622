# Verifies: the pressure drop of a packed (fixed) bed of 1 mm spheres below minimum
# fluidization (U = 0.3 m/s < U_mf = 0.53-0.58 m/s, PHYSICS.md 5.3) against the drag law's
# -dP/dz = n f^B(eps, U/eps) evaluated, cell layer by cell layer, at the MEASURED voidage
# (tests/verification/test_e2e_coupled.py, tests `packed_*`, `formulations`, `parallel`).
# Periodic side boundaries (no wall friction, no wall packing), gas periodic in x and
# two-dimensional (one cell along y). Young's modulus is reduced from 1e8 to 1e6 Pa (a
# static bed's pressure drop does not depend on the contact stiffness) so that
# time.dt = 2e-5 s resolves the Rayleigh time (1.4e-4 s); the gas is solved every 5 steps.
name: verification-packed-bed
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.004, 0.004, 0.1]
  boundaries: {x: periodic, y: periodic, z: wall}
materials:
  glass: {density: 2500, youngs_modulus: 1.0e6, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: p, diameter: 0.001, count: 700, material: glass}
insertion:
  method: random
  region: {lo: [0.0, 0.0, 0.0], hi: [0.004, 0.004, 0.098]}
  seed: 1
time:
  dt: 2.0e-5
gas:
  density: 1.205
  viscosity: 1.8e-5
  cells: [1, 1, 100]
  formulation: B
  drag: di-felice
  di_felice_form: original
  coupling_interval: 5
  walls: free-slip
phases:
  - {name: settle, duration: 0.25, gas: off}
  - {name: flow, duration: 0.1, inlet_velocity: 0.3}
output:
  timeseries_every: 2.0e-3
  snapshot_every: 0.1
  checkpoint_every: 0
  lacey: {cells: [1, 1, 4], min_particles: 5}
  profile: {layers: 8}
