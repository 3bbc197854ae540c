# Planar 3-RRR parallel manipulator. Base joints A_i on a circle of radius ra at 90, 210 and
# 330 degrees, driven by theta_i (absolute angle of the proximal link l1); each distal link l2
# joins the elbow to the platform joint P_i, on a circle of radius rp about the platform
# origin. The passive variables are the platform pose (x, y, psi); the elbow and platform
# joint angles are eliminated by writing each distal link as a distance.
name: planar_3rrr
kind: closed_chain
parameters: {ra: 1, rp: 0.25, l1: 0.6, l2: 0.6}
actuated: [theta1, theta2, theta3]
passive:
  - {name: x, type: prismatic}
  - {name: y, type: prismatic}
  - psi
chains:
  arm1:
    convention: standard
    base: {xyz: [ra*cos(90deg), ra*sin(90deg), 0]}
    joints: [{type: revolute, var: theta1, a: l1, alpha: 0, d: 0}]
  arm2:
    convention: standard
    base: {xyz: [ra*cos(210deg), ra*sin(210deg), 0]}
    joints: [{type: revolute, var: theta2, a: l1, alpha: 0, d: 0}]
  arm3:
    convention: standard
    base: {xyz: [ra*cos(330deg), ra*sin(330deg), 0]}
    joints: [{type: revolute, var: theta3, a: l1, alpha: 0, d: 0}]
bodies:
  platform:
    xyz: [x, y, 0]
    rpy: [0, 0, psi]
    points:
      p1: [rp*cos(90deg), rp*sin(90deg), 0]
      p2: [rp*cos(210deg), rp*sin(210deg), 0]
      p3: [rp*cos(330deg), rp*sin(330deg), 0]
constraints:
  - {distance: [arm1, platform.p1], length: l2}
  - {distance: [arm2, platform.p2], length: l2}
  - {distance: [arm3, platform.p3], length: l2}
output:
  point: platform
  body: platform
home: {theta1: -38.68deg, theta2: 81.32deg, theta3: 201.32deg, x: 0, y: 0, psi: 0}
