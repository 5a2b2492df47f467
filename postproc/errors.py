"""Re-exported from ``jamcommon.errors`` (the floor jamrod and postproc share)."""
from jamcommon.errors import UserError  # noqa: F401
