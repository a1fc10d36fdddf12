"""Former name of :mod:`alys.core.model`, kept so that existing scripts still run."""
from alys.core.model import *  # noqa: F401,F403
from alys.core.model import __all__  # noqa: F401
