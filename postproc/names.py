"""Re-exported from ``jamcommon.names`` (the floor jamrod and postproc share)."""
from jamcommon.names import *  # noqa: F401,F403
