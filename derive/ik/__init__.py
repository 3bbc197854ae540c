"""Inverse differential kinematics in emitted code: joint rates from a desired twist
(inverse, pseudo-inverse, damped least squares, null space), objective gradients and one
CLIK step (seed 004)."""
