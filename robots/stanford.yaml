# Stanford manipulator (Siciliano et al., seeds 001 and 004): RRP arm with a spherical wrist.
# Standard DH; joint 3 is prismatic (the seeds' d3 is q3 here).
name: stanford
convention: standard
parameters: {d2: 0.2, d6: 0.1}
joints:
  - {type: revolute,  a: 0, alpha: -pi/2, d: 0}
  - {type: revolute,  a: 0, alpha: pi/2,  d: d2}
  - {type: prismatic, a: 0, alpha: 0,     theta: 0, qlim: [0.2, 1.0]}
  - {type: revolute,  a: 0, alpha: -pi/2, d: 0}
  - {type: revolute,  a: 0, alpha: pi/2,  d: 0}
  - {type: revolute,  a: 0, alpha: 0,     d: d6}
