# SCARA arm: two parallel vertical revolute axes, a vertical slide and a tool roll.
# Standard DH; alpha2 = pi turns z2 downwards so the slide descends for positive q3.
name: scara
convention: standard
parameters: {d1: 0.4, a1: 0.35, a2: 0.3, d4: 0.05}
joints:
  - {type: revolute,  a: a1, alpha: 0,  d: d1}
  - {type: revolute,  a: a2, alpha: pi, d: 0}
  - {type: prismatic, a: 0,  alpha: 0,  theta: 0, qlim: [0, 0.3]}
  - {type: revolute,  a: 0,  alpha: 0,  d: d4}
