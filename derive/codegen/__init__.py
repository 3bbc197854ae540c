"""Code generation: what to emit (:mod:`.unit`), how to print it, and the templates' driver."""
