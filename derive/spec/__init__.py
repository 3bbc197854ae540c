"""Stage 1, input: spec files (DH YAML, URDF, closed chains) to frozen, validated spec objects.

Every value is parsed by the whitelist grammar of :mod:`.expr`; every error names file, line
and field. Entry point: :func:`derive.spec.load.load_spec`."""
