# Verifies: a bed of 1 mm spheres fluidized well above minimum fluidization (U = 1.5 m/s,
# about 2.6 U_mf of Di Felice (original form), PHYSICS.md 5.3; terminal velocity 5.99 m/s, so
# nothing is blown out) carries its buoyant weight: the time-averaged pressure_drop equals the
# buoyant weight over the cross-section, W_b/A, corrected by the whole-bed momentum balance
# (change of the particles' momentum over the averaging window, from the snapshots) and by
# the half of the bottom cell layer that lies below the bottom cell centre where pressure_drop
# is taken (SPEC.md), within 3 %; and the gas and the particles agree (Newton's third law: the
# pressure_drop equals the mean fluid force on the particles, bottom-layer corrected, within
# 1.5 %) (tests/verification/test_e2e_coupled.py, tests `fluidized`, `fluidized_A`).
# Periodic side boundaries (no wall friction), free-slip gas walls. The column is 0.3 m tall
# for a 25 mm bed: in this narrow column the bed slugs, and under model A the slugs throw
# particles up to 0.12 m; with the lid at 0.1 m some stayed pinned under it (30 of 600, held by
# the gas against the lid: 5 % of the weight off the pressure drop), which the check cannot
# tell from a momentum error. Young's modulus reduced from 1e8 to 1e6 Pa (the pressure drop of
# a fluidized bed is its weight, whatever the stiffness) so that time.dt = 2e-5 s resolves the
# Rayleigh time (1.4e-4 s) and the collision time; the gas is solved every 5 steps.
name: verification-fluidized-bed
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.008, 0.004, 0.3]
  boundaries: {x: periodic, y: periodic, z: wall}
materials:
  glass: {density: 2500, youngs_modulus: 1.0e6, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: p, diameter: 0.001, count: 600, material: glass}
insertion:
  method: random
  region: {lo: [0.0, 0.0, 0.0], hi: [0.008, 0.004, 0.06]}
  seed: 2
time:
  dt: 2.0e-5
gas:
  density: 1.205
  viscosity: 1.8e-5
  cells: [2, 1, 300]
  formulation: B
  drag: di-felice
  di_felice_form: original
  coupling_interval: 5
  walls: free-slip
phases:
  - {name: settle, duration: 0.15, gas: off}
  - {name: fluidize, duration: 2.0, inlet_velocity: 1.5}
output:
  timeseries_every: 2.0e-3
  snapshot_every: 0.05
  checkpoint_every: 0
  lacey: {cells: [2, 1, 4], min_particles: 5}
  profile: {layers: 10}
