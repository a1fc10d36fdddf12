"""The installed package version (the source tree's when not installed)."""
from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("alys")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0+src"
