# PUMA 560, standard DH (Corke's table, Robotics Toolbox for Python `models.DH.Puma560`).
name: puma560
convention: standard
parameters:
  a2: 0.4318
  a3: 0.0203
  d3: 0.15005
  d4: 0.4318
joints:
  - {type: revolute, a: 0,  alpha: pi/2,  d: 0,  qlim: [-160deg, 160deg]}
  - {type: revolute, a: a2, alpha: 0,     d: 0,  qlim: [-110deg, 110deg]}
  - {type: revolute, a: a3, alpha: -pi/2, d: d3, qlim: [-135deg, 135deg]}
  - {type: revolute, a: 0,  alpha: pi/2,  d: d4, qlim: [-266deg, 266deg]}
  - {type: revolute, a: 0,  alpha: -pi/2, d: 0,  qlim: [-100deg, 100deg]}
  - {type: revolute, a: 0,  alpha: 0,     d: 0,  qlim: [-266deg, 266deg]}
tool: {xyz: [0, 0, 0.05], rpy: [0, 0, 0]}
