"""derive: symbolic velocity kinematics and code generation for robot manipulators."""

__version__ = "0.1.0"
