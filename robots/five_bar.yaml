# Planar five-bar (two serial sub-chains closed on each other): base joints A1 = (-d/2, 0) and
# A2 = (d/2, 0) driven by theta1, theta2 (proximal links l1); distal links l2 join at the tip,
# with passive relative angles phi1, phi2 at the elbows. The loop closes where both chains end.
name: five_bar
kind: closed_chain
parameters: {d: 0.3, l1: 0.25, l2: 0.35}
actuated: [theta1, theta2]
passive: [phi1, phi2]
chains:
  left:
    convention: standard
    base: {xyz: [-d/2, 0, 0]}
    joints:
      - {type: revolute, var: theta1, a: l1, alpha: 0, d: 0}
      - {type: revolute, var: phi1, a: l2, alpha: 0, d: 0}
  right:
    convention: standard
    base: {xyz: [d/2, 0, 0]}
    joints:
      - {type: revolute, var: theta2, a: l1, alpha: 0, d: 0}
      - {type: revolute, var: phi2, a: l2, alpha: 0, d: 0}
constraints:
  - {coincide: [left, right], axes: [x, y]}
output:
  point: left                   # the tip; no output body, so rows wx, wy, wz are zero
home: {theta1: 120deg, theta2: 60deg, phi1: -60deg, phi2: 60deg}
