# Malformed case for the case-layer error table (tests/unit/test_case_bad_inputs.cpp).
name: bad
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.01, 0.01, 0.02]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3}
  steel: {density: 7800, youngs_modulus: 2.0e9, poisson_ratio: 0.28}
species:
  - {name: beads, diameter: 0.001, count: 100}
phases:
  - {name: settle, duration: 0.01, gas: off}
