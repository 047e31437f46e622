# Verifies: the normal restitution coefficient of the hertz-mindlin law (PHYSICS.md 1.3)
# through the whole solver. 400 head-on pairs of 1 mm glass spheres (restitution_pairs.csv:
# on a 2 mm lattice, each pair 0.10-0.14 mm apart along z, so that the contacts start at every
# phase of a step, closing at 1 m/s), no gravity, no gas.
# Analytic: YU6 with damping 0.2 and tensile_force allow gives e = 0.5449 for any speed and
# stiffness (tests/data/reference/restitution_targets.json); the collision lasts 4.38e-5 s,
# 17.5 steps of the paper's dt = 2.5e-6 s. A contact that starts exactly at a step gives
# e = 0.5457-0.5468 there (PHYSICS.md 1.3); over all phases of the onset the mean is 0.5397
# (-1.0 %), and the error halves with dt (first order: the onset and the end of the contact
# fall inside a step). tools/workprec.py (problem `restitution`) measures e = relative normal
# speed after / before, the mean over the pairs, from the last snapshot.
name: verification-restitution-pairs
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.04, 0.04, 0.0045]
  gravity: [0.0, 0.0, 0.0]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}
species:
  - {name: p, diameter: 0.001, material: glass}
contact:
  model: hertz-mindlin
  damping_prefactor: 6
  tensile_force: allow
insertion:
  method: file
  file: restitution_pairs.csv
time:
  dt: 2.5e-6
phases:
  - {name: collide, duration: 6.0e-4}
output:
  timeseries_every: 1.0e-5
  snapshot_every: 6.0e-4
  checkpoint_every: 0
