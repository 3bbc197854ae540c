# Planar two-link arm (seeds 000, 002, 004). Standard DH; both axes along z0.
name: planar2r
convention: standard
parameters: {a1: 1.0, a2: 1.0}
joints:
  - {type: revolute, a: a1, alpha: 0, d: 0}
  - {type: revolute, a: a2, alpha: 0, d: 0}
