"""Platform parameters to and from plain dicts (what crosses process boundaries and scenario
tables).

The parameter names and their defaults live in C++ (``Platform.parameter_names``; the values
and their sources are listed in docs/mechanism.md); this module only moves values. Reading
overlays the values on the reference mechanism; unknown keys are an error. A platform's TOML
file is read and written by the core's own pair, ``Platform.from_toml`` and
``Platform.to_toml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hexapilot._core import ParameterError, Platform

__all__ = [
    "ParameterError",
    "platform_from_dict",
    "platform_to_dict",
]


def platform_to_dict(platform: Platform) -> dict[str, Any]:
    """All parameters as plain Python values (floats and nested lists), SI units.

    Parameters
    ----------
    platform : Platform
        The mechanism.
    """
    return platform.to_dict()


def platform_from_dict(values: Mapping[str, Any], base: Platform | None = None) -> Platform:
    """A Platform: ``base`` (default the reference mechanism) with ``values`` overlaid.

    The merged set is validated once, as a whole (the C++ ``Platform.from_dict``), so a
    consistent change of several lengths is accepted where one at a time would not be.

    Parameters
    ----------
    values : mapping name -> value
        Parameters of ``Platform.parameter_names`` (SI units, radians).
    base : Platform, optional
        The platform to start from (copied; default the reference mechanism).

    Raises
    ------
    ParameterError
        An unknown key or an invalid value; ``.parameter`` names the field.
    """
    return Platform.from_dict(values, base=base)
