"""Scenario files: the packaged ones and TOML files, loaded and validated."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import tomllib

from hexapilot.scenario.model import Scenario, scenario_from_dict
from hexapilot.scenario.schema import ScenarioError


def builtin_scenarios() -> list[str]:
    """Names of the packaged scenarios (python/hexapilot/scenarios/*.toml)."""
    folder = resources.files("hexapilot") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a packaged scenario by name (``path1``) or a TOML file by path, and validate it.

    Parameters
    ----------
    name_or_path : str or Path
        A packaged scenario's name (``path1``) or a TOML file.
    """
    s = str(name_or_path)
    if s.endswith(".toml") or "/" in s or Path(s).is_file():
        path = Path(s)
        if not path.is_file():
            raise ScenarioError("", f"no such scenario file: {path}", s)
        text, source, base = path.read_text(), str(path), path.parent
    else:
        names = builtin_scenarios()
        if s not in names:
            raise ScenarioError(
                "scenario",
                f"unknown scenario {s!r}; built-in scenarios: "
                f"{', '.join(names)} (or give a path to a .toml file)",
            )
        text = (resources.files("hexapilot") / "scenarios" / f"{s}.toml").read_text()
        source, base = f"{s}.toml", Path.cwd()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"not valid TOML: {exc}", source) from None
    return scenario_from_dict(data, source=source, base_dir=base)
