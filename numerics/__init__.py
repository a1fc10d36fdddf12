"""Numerical side of alys: exact steady states, flow curves and their checks."""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("alys")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0+src"
