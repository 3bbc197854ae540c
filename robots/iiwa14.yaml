# KUKA LBR iiwa 14 R820, a 7-joint redundant arm. Standard DH (spherical shoulder and
# wrist, elbow in between); limits from the datasheet.
name: iiwa14
convention: standard
parameters: {d1: 0.36, d3: 0.42, d5: 0.4, d7: 0.126}
joints:
  - {type: revolute, a: 0, alpha: -pi/2, d: d1, qlim: [-170deg, 170deg]}
  - {type: revolute, a: 0, alpha: pi/2,  d: 0,  qlim: [-120deg, 120deg]}
  - {type: revolute, a: 0, alpha: pi/2,  d: d3, qlim: [-170deg, 170deg]}
  - {type: revolute, a: 0, alpha: -pi/2, d: 0,  qlim: [-120deg, 120deg]}
  - {type: revolute, a: 0, alpha: -pi/2, d: d5, qlim: [-170deg, 170deg]}
  - {type: revolute, a: 0, alpha: pi/2,  d: 0,  qlim: [-120deg, 120deg]}
  - {type: revolute, a: 0, alpha: 0,     d: d7, qlim: [-175deg, 175deg]}
