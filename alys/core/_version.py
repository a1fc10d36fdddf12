"""The installed package version (the source tree's when not installed).

Looked up on first use: ``importlib.metadata`` costs tens of milliseconds at
start-up, which ``alys --help`` should not pay.
"""


def _lookup():
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("alys")
    except PackageNotFoundError:  # running from a source tree
        return "0.3.0.dev0+src"


def __getattr__(name):
    if name == "__version__":
        value = globals()["__version__"] = _lookup()
        return value
    raise AttributeError(f"module 'alys.core._version' has no attribute {name!r}")
