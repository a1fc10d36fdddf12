"""``alys verify``: every predicted exponent beside its measured value."""
from .table import VerifyResult, verify, write_outputs

__all__ = ["verify", "VerifyResult", "write_outputs"]
