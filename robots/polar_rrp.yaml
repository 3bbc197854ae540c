# Polar (spherical-coordinate) RRP manipulator of seed 002, Example 3-1: joint 1 about the
# vertical b0, joint 2 about b1 = (-s1, c1, 0) at height l0, then the radial slide d3 along
# b2 = (c1 s2, s1 s2, c2). Standard DH.
name: polar_rrp
convention: standard
parameters: {l0: 0.5}
joints:
  - {type: revolute,  a: 0, alpha: -pi/2, d: l0}
  - {type: revolute,  a: 0, alpha: pi/2,  d: 0}
  - {type: prismatic, a: 0, alpha: 0,     theta: 0, qlim: [0.1, 1.0]}
