# Feng & Yu 2004 (Ind. Eng. Chem. Res. 43:8378), Table 2: the binary bed of 25 000 glass spheres
# (22 223 x 1 mm flotsam, 2 777 x 2 mm jetsam) in a 65 x 8.1 x 260 mm bed, 20 x 1 x 80 cells.
# This case: model A-surface (the dynamic-pressure force shared by particle surface), U = 1.3 m/s, Di Felice drag in its original reading
# (di_felice_form original: the printed force is the model-A drag, as CFDEM and Lethe; U_mf of
# the jetsam is 1.7x lower than in the feng2004 reading, PHYSICS.md 2.2), scheme 3.
# Part of the Feng & Yu 2004 matrix (cases/feng2004/README.md). Run on its own, this file is the
# paper's whole protocol: random packing (seed 1), 0.6 s settling without gas, 5 s of gas
# at U, 0.5 s frozen bed (gas off) whose layers give profile_freeze.csv. tools/feng2004_matrix.py
# and jobs/feng2004_array.slurm run it instead from the one settled packing that every case of
# the matrix shares (feng2004-settle.yaml): they drop the settle phase and add
#   --set 'insertion={method: checkpoint, file: <settle run>/checkpoint_NNNNNN.h5}'
#   --set 'phases=[<the phases below without settle>]'
# so that there the time axis starts when the gas comes on. Only the gas block and the phases
# may differ between the cases of the matrix (the driver checks it).
name: feng2004-A-surface-1.3-di-felice-original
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
  formulation: A-surface
  drag: di-felice
  di_felice_form: original
  coupling_scheme: 3
  coupling_interval: 1
  voidage: divided
  walls: no-slip
  solver: {rtol: 1.0e-8, petsc_options: ""}
phases:
  - {name: settle,   duration: 0.6, gas: off}
  - {name: fluidize, duration: 5.0, inlet_velocity: 1.3}
  - {name: freeze,   duration: 0.5, gas: off}
output:
  timeseries_every: 1.0e-3
  snapshot_every: 0.05
  checkpoint_every: 0.1
  lacey: {cells: [10, 1, 20], min_particles: 5}
  profile: {layers: 20}
# the bed expands and segregates: repartition when the ranks' step times differ by > 20 %
parallel: {rebalance_threshold: 1.2, rebalance_every: 20, rebalance_measure: time}
