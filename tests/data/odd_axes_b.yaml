# odd_axes.urdf, arm b from l1, a link that is not the root.
name: odd_axes_b
kind: urdf
urdf: odd_axes.urdf
base_link: l1
tip_link: tip_b
