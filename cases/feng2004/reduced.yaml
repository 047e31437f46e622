# A reduced Feng & Yu 2004 bed (same physics, fewer particles in a narrower, shallower bed):
# 1 mm flotsam and 2 mm jetsam, 50/50 by mass, 19.5 x 8.1 x 97.5 mm, 6 x 1 x 30 cells of
# 3.25 mm, model B, Di Felice in its original form (the printed force is the model-A drag,
# PHYSICS.md 2.2: U = 1.3 m/s is 1.24 U_mf of the jetsam, so the bed bubbles and segregates;
# in the paper's own reading, `--set gas.di_felice_form=feng2004`, this small bed stays packed
# at 1.3 m/s). The README's default run uses it; the CI regression test
# (tests/verification, feng_regression) runs a shortened version in the feng2004 reading.
name: default-bed
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.0195, 0.0081, 0.0975]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: flotsam, diameter: 0.001, count: 1600, material: glass}
  - {name: jetsam,  diameter: 0.002, count: 200,  material: glass}
insertion:
  method: random
  seed: 1
time:
  dt: 2.5e-6
gas:
  cells: [6, 1, 30]
  formulation: B
  drag: di-felice
  di_felice_form: original
phases:
  - {name: settle,   duration: 0.15, gas: off}
  - {name: fluidize, duration: 0.6, inlet_velocity: 1.3}
  - {name: freeze,   duration: 0.15, gas: off}
output:
  timeseries_every: 1.0e-3
  snapshot_every: 0.05
  checkpoint_every: 0.25
  lacey: {cells: [3, 1, 10], min_particles: 5}
  profile: {layers: 10}
