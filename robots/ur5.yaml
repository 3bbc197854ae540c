# Universal Robots UR5 from its URDF (robots/ur5.urdf): base_link to the tool0 flange frame.
name: ur5
kind: urdf
urdf: ur5.urdf
base_link: base_link
tip_link: tool0
