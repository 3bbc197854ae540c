# Spherical wrist (Siciliano et al.): three revolute axes meeting at one point. Standard DH.
name: spherical_wrist
convention: standard
parameters: {d6: 0.1}
joints:
  - {type: revolute, a: 0, alpha: -pi/2, d: 0}
  - {type: revolute, a: 0, alpha: pi/2,  d: 0}
  - {type: revolute, a: 0, alpha: 0,     d: d6}
