"""``python -m alys``: the command line of :mod:`alys.cli`."""
from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
