# Three-link planar arm of seed 004's comparison of inverse kinematics algorithms:
# a1 = a2 = a3 = 0.5 m, standard DH, joint limits of the joint-limit objective.
# Two tasks: the pose (px, py, phi) and the position alone (free orientation, r = 2, n = 3).
name: planar3r_clik
convention: standard
parameters: {a1: 0.5, a2: 0.5, a3: 0.5}
joints:
  - {type: revolute, a: a1, alpha: 0, d: 0, qlim: [-2*pi, 2*pi]}
  - {type: revolute, a: a2, alpha: 0, d: 0, qlim: [-pi/2, pi/2]}
  - {type: revolute, a: a3, alpha: 0, d: 0, qlim: [-3*pi/2, -pi/2]}
tasks:
  pose: [vx, vy, wz]
  position: [vx, vy]
