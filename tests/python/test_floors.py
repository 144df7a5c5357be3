"""The floors of the package (docs/architecture.md): the import-linter contracts of pyproject.toml
hold, they see imports made inside functions, and what the contracts cannot see is checked here.

The contracts are run on a copy of the package renamed ``probe`` (so that neither an editable
nor an installed hexapilot is what gets analysed), once as it is and once with deliberately
wrong imports written inside functions.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import tomllib

import hexapilot

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = Path(hexapilot.__file__).parent
PROBE = "probe"


def _probe_copy(tmp_path: Path, inject: dict[str, str] | None = None) -> Path:
    """The package copied as ``probe`` under tmp_path (imports renamed), with ``inject``'s
    functions appended to the named modules, and the contracts of pyproject.toml renamed alike.
    Returns the configuration file."""
    dest = tmp_path / PROBE
    shutil.copytree(PACKAGE, dest, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyi"))
    for f in dest.rglob("*.py"):
        f.write_text(re.sub(r"\bhexapilot\b", PROBE, f.read_text()))
    for module, code in (inject or {}).items():
        f = dest.joinpath(*module.split(".")).with_suffix(".py")
        f.write_text(f.read_text() + "\n\n" + code)
    section = (
        "[tool.importlinter]"
        + (ROOT / "pyproject.toml")
        .read_text()
        .split("[tool.importlinter]", 1)[1]
        .split("\n[tool.ruff]", 1)[0]
    )
    config = tmp_path / "contracts.toml"
    config.write_text(re.sub(r"\bhexapilot\b", PROBE, section))
    return config


def _lint(config: Path) -> subprocess.CompletedProcess:
    code = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    return subprocess.run(
        [sys.executable, "-c", code, "--no-cache", "--config", str(config)],
        cwd=config.parent,
        env={"PYTHONPATH": str(config.parent), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_contracts_hold_and_see_imports_inside_functions(tmp_path):
    clean = _lint(_probe_copy(tmp_path / "clean"))
    assert clean.returncode == 0, clean.stdout + clean.stderr
    assert "Contracts: 4 kept, 0 broken." in clean.stdout
    # Three wrong imports, each inside a function (lazy): an upward one (L0 -> L7), a cycle
    # between two modules of cli/, and matplotlib outside plots/.
    broken = _lint(
        _probe_copy(
            tmp_path / "broken",
            {
                "genes": "def _upward():\n    from probe.cli import main\n\n    return main\n",
                "cli.options": "def _cycle():\n    from probe.cli import tune\n\n    return tune\n",
                "studies.runs": "def _figure():\n    import matplotlib\n\n    return matplotlib\n",
            },
        )
    )
    assert broken.returncode == 1, broken.stdout + broken.stderr
    out = broken.stdout
    assert "probe.genes is not allowed to import probe.cli" in out
    assert "No cycles are allowed in probe.cli" in out
    assert "probe.studies is not allowed to import matplotlib" in out
    assert "Contracts: 1 kept, 3 broken." in out


def test_the_contracts_name_every_module_of_the_package():
    """The layers contract is exhaustive (a new module must be put on a floor), and the
    forbidden contracts list every top-level module but the floor they exempt."""
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
        "contracts"
    ]
    by_id = {c["id"]: c for c in contracts}
    assert by_id["floors"]["exhaustive"] is True
    tops = {
        p.stem if p.is_file() else p.name
        for p in PACKAGE.iterdir()
        if (p.suffix == ".py" or (p / "__init__.py").is_file()) and not p.name.startswith("_")
    }
    for cid, exempt in (("matplotlib", {"plots", "viewer"}), ("argparse", {"cli"})):
        sources = {m.split(".", 1)[1] for m in by_id[cid]["source_modules"]}
        assert sources == tops - exempt, (cid, sorted(tops - exempt - sources))


def test_only_the_extension_is_imported_through_the_package_root():
    """grimp cannot see the extension: an import of ``hexapilot._core`` reads as one of the
    package root, which the layers contract ignores. Every such import really is _core's (an
    ``import hexapilot as hp`` inside the package would hide the floor of what it uses)."""
    graph = grimp.build_graph("hexapilot", cache_dir=None)
    importers = graph.find_modules_that_directly_import("hexapilot")
    assert importers  # the check below looks at something
    wrong = [
        (m, d["line_number"], d["line_contents"])
        for m in sorted(importers)
        for d in graph.get_import_details(importer=m, imported="hexapilot")
        if "_core" not in d["line_contents"]
    ]
    assert not wrong, wrong


def test_importing_a_scenario_loads_neither_deap_nor_scipy_signal():
    """Reading a scenario needs neither the GA (DEAP) nor the cueing domain (nor scipy.signal,
    which nothing in the package needs now that the vestibular filters are the core's); a cueing
    scenario loads the cueing domain (its pipeline is C++: still no scipy.signal), and the GA is
    loaded to tune."""
    code = (
        "import sys; from hexapilot import scenario; scenario.load_scenario('path1'); "
        "print('deap' in sys.modules, 'scipy.signal' in sys.modules "
        "or 'hexapilot.cueing.perception' in sys.modules); "
        "scenario.load_scenario('cue_f16_doublet'); "
        "print('hexapilot.cueing' in sys.modules, 'scipy.signal' in sys.modules); "
        "from hexapilot import tuning; tuning.tune; print('deap' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout.split()
    assert out == ["False", "False", "True", "False", "True"]
