# Planar 3R manipulator of seed 000, in Craig's modified DH convention: each row holds
# a_{i-1} and alpha_{i-1} with theta_i and d_i. The tool frame sits l3 along x3.
name: planar3r
convention: modified
parameters: {l1: 1.0, l2: 0.8, l3: 0.5}
joints:
  - {type: revolute, a: 0,  alpha: 0, d: 0}
  - {type: revolute, a: l1, alpha: 0, d: 0}
  - {type: revolute, a: l2, alpha: 0, d: 0}
tool: {xyz: [l3, 0, 0]}
