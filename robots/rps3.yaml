# 3-RPS parallel manipulator with seed 000's geometry (lectures 3 and 4; Basu and Ghosal 1997).
# Base: three R joints on a circle of radius rb = 1 at 0, 120 and 240 degrees, each axis tangent
# to the circle. Leg i turns about its R axis by theta_i (measured from the inward radial
# direction, up positive) and extends by l_i along itself to a spherical joint S_i. The S_i form
# the top triangle, of circumradius a = 1/2 (side sqrt(3)*a). Leg lengths are actuated, R angles
# passive; the loop-closure equations are the three sides of the triangle.
#
# Leg frame (standard DH): base at (rb cos g, rb sin g, 0) with R = Rz(g + pi) Rx(pi/2), so z is
# the tangent, x points inward and y up; row 1 turns about z by theta - pi/2 and tilts z onto
# the leg (alpha = -pi/2); row 2 slides along it by l.
name: rps3
kind: closed_chain
parameters: {rb: 1, a: 1/2}
actuated:
  - {name: l1, type: prismatic}
  - {name: l2, type: prismatic}
  - {name: l3, type: prismatic}
passive: [theta1, theta2, theta3]
chains:
  leg1:
    convention: standard
    base: {xyz: [rb, 0, 0], rpy: [pi/2, 0, pi]}
    joints:
      - {type: revolute, var: theta1, a: 0, alpha: -pi/2, d: 0, offset: -pi/2}
      - {type: prismatic, var: l1, a: 0, alpha: 0, theta: 0}
  leg2:
    convention: standard
    base: {xyz: [rb*cos(120deg), rb*sin(120deg), 0], rpy: [pi/2, 0, 300deg]}
    joints:
      - {type: revolute, var: theta2, a: 0, alpha: -pi/2, d: 0, offset: -pi/2}
      - {type: prismatic, var: l2, a: 0, alpha: 0, theta: 0}
  leg3:
    convention: standard
    base: {xyz: [rb*cos(240deg), rb*sin(240deg), 0], rpy: [pi/2, 0, 420deg]}
    joints:
      - {type: revolute, var: theta3, a: 0, alpha: -pi/2, d: 0, offset: -pi/2}
      - {type: prismatic, var: l3, a: 0, alpha: 0, theta: 0}
constraints:                    # the sides of the top triangle
  - {distance: [leg1, leg2], length: sqrt(3)*a}
  - {distance: [leg2, leg3], length: sqrt(3)*a}
  - {distance: [leg3, leg1], length: sqrt(3)*a}
points:
  centroid: {centroid: [leg1, leg2, leg3]}
output:
  point: centroid               # rows vx, vy, vz: velocity of the top platform's centroid
  body: [leg1, leg2, leg3]      # rows wx, wy, wz: angular velocity of the top platform
# the seed's configuration for its [J_V]_eq and [J_w]_eq tables
home: {l1: 2/3, l2: 3/5, l3: 3/4, theta1: 0.7593, theta2: 0.2851, theta3: 0.8028}
