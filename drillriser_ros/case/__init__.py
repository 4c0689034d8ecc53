"""What the user says: the case schema (frozen dataclasses with units and ranges) and its
checks. Imports nothing else of the package."""

from .checks import case_from_dict, with_overrides
from .schema import Case, ConfigError, case_to_dict

__all__ = ["Case", "ConfigError", "case_from_dict", "case_to_dict", "with_overrides"]
