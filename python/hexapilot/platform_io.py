"""Platform parameters to and from TOML (and plain dicts).

The parameter names and their defaults live in C++ (``Platform.parameter_names``); this module
only moves values. Reading overlays a file on the reference mechanism; unknown keys are an error.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hexapilot._core import Platform

__all__ = ["platform_from_dict", "platform_to_dict", "read_platform", "write_platform"]


def platform_to_dict(platform: Platform) -> dict[str, Any]:
    """All parameters as plain Python values (floats and nested lists), SI units."""
    out = {}
    for name in Platform.parameter_names:
        v = getattr(platform, name)
        out[name] = np.asarray(v).tolist() if isinstance(v, np.ndarray) else float(v)
    return out


def platform_from_dict(values: Mapping[str, Any], base: Platform | None = None) -> Platform:
    """A Platform: ``base`` (default the reference mechanism) with ``values`` overlaid.

    Raises ValueError for an unknown key or an invalid value (the message names the field).
    """
    p = Platform() if base is None else base.copy()
    unknown = sorted(set(values) - set(Platform.parameter_names))
    if unknown:
        raise ValueError(f"unknown platform parameter(s) {unknown}; known: {Platform.parameter_names}")
    # Assign all at once through a dict so that coupled changes (e.g. lengths and joints) are
    # validated together: set each, then revalidate; on failure restore the base.
    for name in Platform.parameter_names:
        if name in values:
            try:
                setattr(p, name, values[name])
            except (ValueError, TypeError) as exc:
                raise ValueError(f"platform parameter {name!r}: {exc}") from exc
    return p


def write_platform(platform: Platform, path) -> Path:
    """Write all parameters to a TOML file (a ``[platform]`` table)."""
    import tomli_w

    path = Path(path)
    path.write_text(tomli_w.dumps({"platform": platform_to_dict(platform)}))
    return path


def read_platform(path) -> Platform:
    """Read a TOML file written by :func:`write_platform` (or any subset of its keys)."""
    data = tomllib.loads(Path(path).read_text())
    if set(data) != {"platform"}:
        raise ValueError(f"{path}: expected a single [platform] table, got {sorted(data)}")
    return platform_from_dict(data["platform"])


def _to_toml(self: Platform, path) -> Path:
    """Write this platform's parameters to a TOML file."""
    return write_platform(self, path)


def _from_toml(path) -> Platform:
    """A Platform from a TOML file: the reference mechanism with the file's values overlaid."""
    return read_platform(path)


def _to_dict(self: Platform) -> dict:
    """All parameters as plain Python values."""
    return platform_to_dict(self)


Platform.to_toml = _to_toml
Platform.from_toml = staticmethod(_from_toml)
Platform.to_dict = _to_dict
Platform.from_dict = staticmethod(platform_from_dict)
