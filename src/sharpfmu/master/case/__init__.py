"""Case files (TOML): schema, validation and the library objects they describe.

``load_case(path)`` returns a validated ``Case``; every error is a ``CaseError``
(a ValueError) whose message starts with the offending key path.
"""
from sharpfmu.master.case.case import Case, load_case
from sharpfmu.master.case.reader import CaseError

__all__ = ["Case", "CaseError", "load_case"]
