"""Former name of :mod:`alys.model`, kept so that existing scripts still run."""
from alys.model import *  # noqa: F401,F403
from alys.model import __all__  # noqa: F401
