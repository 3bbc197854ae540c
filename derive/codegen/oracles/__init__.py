"""Independent references that ``derive verify`` compares emitted functions with."""
