# Universal Robots UR5, the DH table UR publishes (standard DH), for bench_urdf's comparison
# of the URDF chain's Jacobian size with the textbook one.
name: ur5_dh
convention: standard
parameters: {d1: 0.089159, a2: -0.425, a3: -0.39225, d4: 0.10915, d5: 0.09465, d6: 0.0823}
joints:
  - {type: revolute, a: 0,  alpha: pi/2,  d: d1}
  - {type: revolute, a: a2, alpha: 0,     d: 0}
  - {type: revolute, a: a3, alpha: 0,     d: 0}
  - {type: revolute, a: 0,  alpha: pi/2,  d: d4}
  - {type: revolute, a: 0,  alpha: -pi/2, d: d5}
  - {type: revolute, a: 0,  alpha: 0,     d: d6}
