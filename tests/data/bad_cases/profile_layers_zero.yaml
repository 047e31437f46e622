# Malformed case for the case-layer error table (tests/unit/test_case_bad_inputs.cpp).
name: bad
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.01, 0.01, 0.02]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3}
species:
  - {name: beads, diameter: 0.001, count: 100, material: glass}
phases:
  - {name: settle, duration: 0.01, gas: off}
output:
  profile: {layers: 0}
