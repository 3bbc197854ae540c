"""Stage 4, what is derived from a model: singularities, statics, manipulability and the
inverse-kinematics objectives."""
