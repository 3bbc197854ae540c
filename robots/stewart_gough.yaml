# Stewart-Gough platform (seed 000, lecture 5): six prismatic legs from base points b_i to
# platform points p_i. Base and platform are hexagons on circles of radius rb and rp, their
# vertices in pairs at 120k -/+ beta_b and 120k -/+ beta_p degrees (k = 0, 1, 2); leg i joins
# b_i to p_i. The passive variables are the platform pose: x, y, z and roll, pitch, yaw
# (R = Rz(yaw) Ry(pitch) Rx(roll)); the actuated ones are the six leg lengths.
#
# beta_b = beta_p = 30deg makes both hexagons regular, and rp = rb makes them the same size:
# the seed's example, whose vertical-leg configuration (x = y = 0, no rotation) has three zero
# rows in the force matrix H. That geometry is architecture singular (det H = 0 at every pose:
# base and platform points lie on conics related by a similarity), so the defaults below use
# semi-regular hexagons; the tests substitute the seed's values.
name: stewart_gough
kind: closed_chain
parameters: {rb: 1, rp: 0.6, beta_b: 15deg, beta_p: 45deg}
actuated:
  - {name: l1, type: prismatic}
  - {name: l2, type: prismatic}
  - {name: l3, type: prismatic}
  - {name: l4, type: prismatic}
  - {name: l5, type: prismatic}
  - {name: l6, type: prismatic}
passive:
  - {name: x, type: prismatic}
  - {name: y, type: prismatic}
  - {name: z, type: prismatic}
  - roll
  - pitch
  - yaw
points:
  b1: [rb*cos(-beta_b), rb*sin(-beta_b), 0]
  b2: [rb*cos(beta_b), rb*sin(beta_b), 0]
  b3: [rb*cos(120deg - beta_b), rb*sin(120deg - beta_b), 0]
  b4: [rb*cos(120deg + beta_b), rb*sin(120deg + beta_b), 0]
  b5: [rb*cos(240deg - beta_b), rb*sin(240deg - beta_b), 0]
  b6: [rb*cos(240deg + beta_b), rb*sin(240deg + beta_b), 0]
bodies:
  platform:
    xyz: [x, y, z]
    rpy: [roll, pitch, yaw]
    points:
      p1: [rp*cos(-beta_p), rp*sin(-beta_p), 0]
      p2: [rp*cos(beta_p), rp*sin(beta_p), 0]
      p3: [rp*cos(120deg - beta_p), rp*sin(120deg - beta_p), 0]
      p4: [rp*cos(120deg + beta_p), rp*sin(120deg + beta_p), 0]
      p5: [rp*cos(240deg - beta_p), rp*sin(240deg - beta_p), 0]
      p6: [rp*cos(240deg + beta_p), rp*sin(240deg + beta_p), 0]
constraints:                    # one leg each: |p_i - b_i| = l_i
  - {distance: [b1, platform.p1], length: l1}
  - {distance: [b2, platform.p2], length: l2}
  - {distance: [b3, platform.p3], length: l3}
  - {distance: [b4, platform.p4], length: l4}
  - {distance: [b5, platform.p5], length: l5}
  - {distance: [b6, platform.p6], length: l6}
output:
  point: platform               # rows vx, vy, vz: velocity of the platform origin
  body: platform                # rows wx, wy, wz: angular velocity of the platform
home:                           # all legs sqrt(1 + |p_i - b_i|^2 in plane): the platform at z = 1
  {l1: sqrt(2.36 - 1.2*cos(30deg)), l2: sqrt(2.36 - 1.2*cos(30deg)),
   l3: sqrt(2.36 - 1.2*cos(30deg)), l4: sqrt(2.36 - 1.2*cos(30deg)),
   l5: sqrt(2.36 - 1.2*cos(30deg)), l6: sqrt(2.36 - 1.2*cos(30deg)),
   x: 0, y: 0, z: 1, roll: 0, pitch: 0, yaw: 0}
