# Delta robot (Clavel): three arms on a base circle of radius rb at 0, 120 and 240 degrees,
# each turning about an axis tangent to the circle by theta_i (down positive) with an upper arm
# la; parallelogram forearms of length lb reach the platform points, on a circle of radius rp
# about the platform origin. The parallelograms keep the platform's orientation fixed, so the
# passive variables are its position x, y, z and the angular rows of J are zero.
name: delta
kind: closed_chain
parameters: {rb: 0.2, rp: 0.05, la: 0.2, lb: 0.5}
actuated:
  - {name: theta1, qlim: [-60deg, 100deg]}
  - {name: theta2, qlim: [-60deg, 100deg]}
  - {name: theta3, qlim: [-60deg, 100deg]}
passive:
  - {name: x, type: prismatic}
  - {name: y, type: prismatic}
  - {name: z, type: prismatic}
chains:                         # arm frame: x outward radial, y down, z the tangent
  arm1:
    convention: standard
    base: {xyz: [rb, 0, 0], rpy: [-pi/2, 0, 0]}
    joints: [{type: revolute, var: theta1, a: la, alpha: 0, d: 0}]
  arm2:
    convention: standard
    base: {xyz: [rb*cos(120deg), rb*sin(120deg), 0], rpy: [-pi/2, 0, 120deg]}
    joints: [{type: revolute, var: theta2, a: la, alpha: 0, d: 0}]
  arm3:
    convention: standard
    base: {xyz: [rb*cos(240deg), rb*sin(240deg), 0], rpy: [-pi/2, 0, 240deg]}
    joints: [{type: revolute, var: theta3, a: la, alpha: 0, d: 0}]
bodies:
  platform:
    xyz: [x, y, z]
    points:
      p1: [rp, 0, 0]
      p2: [rp*cos(120deg), rp*sin(120deg), 0]
      p3: [rp*cos(240deg), rp*sin(240deg), 0]
constraints:
  - {distance: [arm1, platform.p1], length: lb}
  - {distance: [arm2, platform.p2], length: lb}
  - {distance: [arm3, platform.p3], length: lb}
output:
  point: platform
  body: platform
home: {theta1: 30deg, theta2: 30deg, theta3: 30deg, x: 0, y: 0, z: -0.5}
