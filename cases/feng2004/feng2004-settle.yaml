# Feng & Yu 2004: the shared settled packing of the matrix (cases/feng2004/README.md). Random,
# non-overlapping insertion of the 25 000 spheres (seed 1) in the whole bed, then 0.6 s of
# settling under gravity without gas; the run ends with a checkpoint (checkpoint_NNNNNN.h5 in
# the run folder) from which every case of the matrix starts with
#   --set 'insertion={method: checkpoint, file: <that checkpoint>}'
# (tools/feng2004_matrix.py and jobs/feng2004_array.slurm pass it). The bed, the insertion and
# the settle phase are those of every feng2004-*.yaml matrix case; the gas block is that of
# feng2004-B-1.3 (unused: no phase has gas, so this is a DEM-only run). As the bed settles
# from the whole height to the bottom fifth, the spatial partition is remade whenever the
# ranks' measured step times differ by more than 20 % (checked every 20 neighbour-list rebuilds).
name: feng2004-settle
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.065, 0.0081, 0.26]
  gravity: [0.0, 0.0, -9.81]
  boundaries: {x: wall, y: wall, z: wall}
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
wall_material: glass
species:
  - {name: flotsam, diameter: 0.001, count: 22223, material: glass}
  - {name: jetsam,  diameter: 0.002, count: 2777,  material: glass}
contact:
  model: hertz-mindlin
  damping_prefactor: 6
  tensile_force: allow
insertion:
  method: random
  region: {lo: [0.0, 0.0, 0.0], hi: [0.065, 0.0081, 0.26]}
  seed: 1
time:
  dt: 2.5e-6
gas:
  density: 1.205
  viscosity: 1.8e-5
  cells: [20, 1, 80]
  formulation: B
  drag: di-felice
  di_felice_form: feng2004
  coupling_scheme: 3
  coupling_interval: 1
  voidage: divided
  walls: no-slip
  solver: {rtol: 1.0e-8, petsc_options: ""}
phases:
  - {name: settle,   duration: 0.6, gas: off}
output:
  timeseries_every: 1.0e-3
  snapshot_every: 0.1
  checkpoint_every: 0
  lacey: {cells: [10, 1, 20], min_particles: 5}
  profile: {layers: 20}
parallel: {rebalance_threshold: 1.2, rebalance_every: 20, rebalance_measure: time}
