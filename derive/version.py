"""The installed distribution's version (a checkout that is not installed says 0.1.0)."""
from __future__ import annotations

from importlib import metadata

try:
    VERSION = metadata.version("derive")
except metadata.PackageNotFoundError:
    VERSION = "0.1.0"
