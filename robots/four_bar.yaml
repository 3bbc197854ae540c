# Planar four-bar (seed 000, lecture 3): ground link l0 from O1 (origin) to O4 = (l0, 0),
# crank l1 at O1 driven by theta1, coupler l2 (relative angle phi2 at O2), rocker l3 at O4
# (absolute angle phi1). The constraints are the seed's eta1, eta2 as written.
name: four_bar
kind: closed_chain
parameters: {l0: 1.0, l1: 0.4, l2: 1.0, l3: 0.8}
actuated: [theta1]
passive: [phi1, phi2]
constraints:                    # eta(theta, phi) = 0, one expression per equation
  - l1*cos(theta1) + l2*cos(theta1 + phi2) - l0 - l3*cos(phi1)
  - l1*sin(theta1) + l2*sin(theta1 + phi2) - l3*sin(phi1)
points:                         # named points, [x, y, z] expressions of theta and phi
  tip: [l1*cos(theta1) + l2*cos(theta1 + phi2), l1*sin(theta1) + l2*sin(theta1 + phi2), 0]
output:
  point: tip                    # the point whose linear velocity forms rows vx, vy, vz
