# Valid case with insertion from a particle file (packing.csv beside this file).
name: packing
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.01, 0.01, 0.02]
materials:
  glass: {density: 2500, youngs_modulus: 1.0e8, poisson_ratio: 0.3, sliding_friction: 0.3, damping: 0.2}
species:
  - {name: small, diameter: 0.001, material: glass}
  - {name: large, diameter: 0.002, material: glass}
insertion: {method: file, file: packing.csv}
phases:
  - {name: settle, duration: 0.01, gas: off}
