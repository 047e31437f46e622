# Every key of SPEC.md's schema, with non-default values where a default exists.
name: full-case_1.0
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.065, 0.0081, 0.26]
  gravity: [0.0, 0.0, -9.0]
  boundaries: {x: periodic, y: wall, z: wall}
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
  steel: {density: 7800, youngs_modulus: 2.0e9, poisson_ratio: 0.28,
          sliding_friction: 0.2, rolling_friction: 1.0e-5, damping: 0.1}
wall_material: steel
species:
  - {name: flotsam, diameter: 0.001, count: 2000, material: glass}
  - {name: jetsam,  diameter: 0.002, count: 250,  material: steel}
contact:
  model: hertz-mindlin
  damping_prefactor: 8
  tensile_force: clamp
insertion:
  method: random
  region: {lo: [0.0, 0.0, 0.01], hi: [0.065, 0.0081, 0.2]}
  seed: 7
time:
  dt: 2.0e-6
gas:
  density: 1.2
  viscosity: 1.9e-5
  cells: [20, 1, 80]
  formulation: A-surface
  drag: di-felice
  di_felice_form: feng2004
  coupling_scheme: 2
  coupling_interval: 4
  voidage: centroid
  walls: free-slip
  solver: {rtol: 1.0e-6, petsc_options: "-ksp_type cg"}
phases:
  - {name: settle,   duration: 0.1, gas: off}
  - {name: fluidize, duration: 0.2, inlet_velocity: 1.3}
  - {name: freeze,   duration: 0.05, gas: off}
output:
  timeseries_every: 2.0e-3
  snapshot_every: 0
  checkpoint_every: 0.25
  lacey: {cells: [5, 1, 10], min_particles: 3}
  profile: {layers: 10}
