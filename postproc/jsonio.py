"""Re-exported from ``jamcommon.jsonio`` (the floor jamrod and postproc share)."""
from jamcommon.jsonio import dumps, plain, write_json  # noqa: F401
