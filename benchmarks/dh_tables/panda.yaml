# Franka Emika Panda, the modified DH table Franka publishes (flange 0.107 m past joint 7),
# for bench_urdf's comparison of the URDF chain's Jacobian size with the textbook one.
name: panda_dh
convention: modified
parameters: {d1: 0.333, d3: 0.316, a3: 0.0825, d5: 0.384, a6: 0.088, dF: 0.107}
joints:
  - {type: revolute, a: 0,   alpha: 0,     d: d1}
  - {type: revolute, a: 0,   alpha: -pi/2, d: 0}
  - {type: revolute, a: 0,   alpha: pi/2,  d: d3}
  - {type: revolute, a: a3,  alpha: pi/2,  d: 0}
  - {type: revolute, a: -a3, alpha: -pi/2, d: d5}
  - {type: revolute, a: 0,   alpha: pi/2,  d: 0}
  - {type: revolute, a: a6,  alpha: pi/2,  d: 0}
tool: {xyz: [0, 0, dF], rpy: [0, 0, 0]}
