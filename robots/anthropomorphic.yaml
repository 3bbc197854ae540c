# Anthropomorphic arm (Siciliano et al., seeds 001 and 004): three revolute joints,
# shoulder pair intersecting, elbow parallel to the shoulder pitch. Standard DH.
name: anthropomorphic
convention: standard
parameters: {a2: 0.5, a3: 0.4}
joints:
  - {type: revolute, a: 0,  alpha: pi/2, d: 0}
  - {type: revolute, a: a2, alpha: 0,    d: 0}
  - {type: revolute, a: a3, alpha: 0,    d: 0}
