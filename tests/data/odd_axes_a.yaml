# odd_axes.urdf, arm a (continuous, plane, prismatic and general axes) from the root link.
name: odd_axes_a
kind: urdf
urdf: odd_axes.urdf
base_link: base
tip_link: tip_a
