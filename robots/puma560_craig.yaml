# PUMA 560 in Craig's modified DH convention (Craig, Introduction to Robotics, Table 3.4;
# lengths as in Corke's Puma560 tables). Each row: a_{i-1}, alpha_{i-1}, d_i, theta_i.
name: puma560_craig
convention: modified
parameters:
  a2: 0.4318
  a3: 0.0203
  d3: 0.15005
  d4: 0.4318
joints:
  - {type: revolute, a: 0,  alpha: 0,      d: 0}
  - {type: revolute, a: 0,  alpha: -90deg, d: 0}
  - {type: revolute, a: a2, alpha: 0,      d: d3}
  - {type: revolute, a: a3, alpha: -90deg, d: d4}
  - {type: revolute, a: 0,  alpha: 90deg,  d: 0}
  - {type: revolute, a: 0,  alpha: -90deg, d: 0}
