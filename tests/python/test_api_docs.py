"""Meta-tests of the public surface: the type stub has not drifted from the extension, and
every argument of the public Python functions is documented."""

import dataclasses
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import hexapilot as hp
from hexapilot import _core

STUB = Path(hp.__file__).with_name("_core.pyi")


def _public(obj):
    return {n for n in dir(obj) if not n.startswith("_")}


def test_stub_lists_every_public_name_of_the_extension():
    text = STUB.read_text()
    missing = [n for n in _public(_core) if not re.search(rf"\b{n}\b", text)]
    assert not missing, f"_core.pyi is stale (regenerate with pybind11-stubgen): {missing}"
    for cls in (_core.Platform, _core.Controller, _core.Trajectory, _core.Pilot):
        body = text.split(f"class {cls.__name__}", 1)[1].split("\nclass ", 1)[0]
        stale = [n for n in _public(cls) if not re.search(rf"\b{n}\b", body)]
        assert not stale, f"_core.pyi's {cls.__name__} lacks {stale}"


def _public_modules():
    """Every module of the package but the extension (its stub is checked above)."""
    names = ["hexapilot"]
    for info in pkgutil.walk_packages(hp.__path__, "hexapilot."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return [importlib.import_module(n) for n in names]


def _public_callables():
    """(qualified name, callable, docstring owner) of every public function, class and
    method defined in Python: a module's ``__all__`` (or its public names), walked."""
    seen, out = set(), []
    for module in _public_modules():
        names = getattr(module, "__all__", None) or _public(module)
        for name in names:
            obj = getattr(module, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)) or id(obj) in seen:
                continue
            owner = getattr(obj, "__module__", "") or ""
            if not owner.startswith("hexapilot") or owner.startswith("hexapilot._core"):
                continue  # imported from elsewhere, or the extension (documented in C++)
            seen.add(id(obj))
            out.append((f"{obj.__module__}.{obj.__qualname__}", obj))
            if inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    if mname.startswith("_"):
                        continue
                    func = (
                        member.__func__
                        if isinstance(member, (classmethod, staticmethod))
                        else member
                    )
                    if inspect.isfunction(func):
                        out.append((f"{obj.__module__}.{func.__qualname__}", func))
    return out


def _parameters(obj):
    if inspect.isclass(obj):
        if dataclasses.is_dataclass(obj):
            return [f.name for f in dataclasses.fields(obj) if f.init]
        init = vars(obj).get("__init__")
        if init is None:
            return []
        target = init
    else:
        target = obj
    skip = ("self", "cls")
    return [
        n
        for n, p in inspect.signature(target).parameters.items()
        if n not in skip and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]


CALLABLES = _public_callables()


def test_the_walk_finds_the_public_api():
    names = {n for n, _ in CALLABLES}
    for expected in (
        "hexapilot.simulation.simulate",
        "hexapilot.tuning.ga.tune",
        "hexapilot.simulation.tabulated",
        "hexapilot.io.RunFolder",
        "hexapilot.genes.GeneBounds.contains",
    ):
        assert expected in names, expected
    assert len(CALLABLES) > 100


@pytest.mark.parametrize("name,obj", CALLABLES, ids=[n for n, _ in CALLABLES])
def test_every_argument_is_documented(name, obj):
    doc = inspect.getdoc(obj) or ""
    undocumented = [n for n in _parameters(obj) if not re.search(rf"(^|[\s,*]){n}\b", doc)]
    assert not undocumented, f"{name}: undocumented {undocumented}"


def _layout_rows(readme: str) -> list[tuple[str, str]]:
    """(path cell, what cell) of every row of the README's layout table."""
    table = readme.split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and len(cells) == 2 and cells[0] not in ("path", "---"):
            rows.append((cells[0], cells[1]))
    return rows


def _ticks(text: str) -> list[str]:
    return re.findall(r"`([^`]+)`", text)


def _covers(files: list[str], rows: list[tuple[str, str]]) -> dict[str, list[str]]:
    """For every tracked file, the places that name it: 'row N' when the row's path cell names
    it (a path, a name beside a path, a glob), 'row N token' for each `token` of the folder
    row that holds it most closely (its name, or its topic: `params` names .hpp and .cpp)."""
    import fnmatch

    explicit: dict[str, list[str]] = {f: [] for f in files}
    folders: list[tuple[str, int]] = []
    for n, (paths, _) in enumerate(rows):
        base = ""
        for item in _ticks(paths):
            path = item if "/" in item or not base else base + item
            if path.endswith("/"):
                folders.append((path, n))
                base = path
                continue
            base = path.rsplit("/", 1)[0] + "/" if "/" in path else ""
            for f in files:
                if f == path or fnmatch.fnmatchcase(f, path):
                    explicit[f].append(f"row {n}")
    out = {}
    for f in files:
        holders = [(d, n) for d, n in folders if f.startswith(d)]
        names = list(explicit[f])
        if holders:
            n = max(holders, key=lambda h: len(h[0]))[1]
            tokens = _ticks(rows[n][1])
            name, stem = Path(f).name, Path(f).stem
            hits = [t for t in tokens if t == name] or [t for t in tokens if t == stem]
            names += [f"row {n} {t}" for t in hits]
        out[f] = names
    return out


def test_readme_layout_names_every_file_exactly_once():
    """The README's layout table names every tracked file exactly once (by its path, or by its
    name in the row of its folder), names no file that is not there, and has no row twice."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    files = subprocess.run(
        ["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True
    ).stdout.split()
    rows = _layout_rows((root / "README.md").read_text())
    assert len(rows) > 10
    firsts = [paths for paths, _ in rows]
    assert len(set(firsts)) == len(firsts), "a layout row appears twice"
    named = _covers(files, rows)
    wrong = {f: where for f, where in named.items() if len(where) != 1}
    assert not wrong, f"README's layout table names these files other than once: {wrong}"
    # A file name in a folder's row that the folder does not hold is a stale row.
    suffixes = (".py", ".cpp", ".hpp", ".md", ".toml", ".sh", ".pyi")
    for paths, what in rows:
        folder = [t for t in _ticks(paths) if t.endswith("/")]
        for token in _ticks(what) if folder else []:
            if token.endswith(suffixes) and "/" not in token:
                held = any(f.startswith(d) and Path(f).name == token for d in folder for f in files)
                assert held, f"README's row {paths} names {token}, which is not there"


def test_the_layout_check_catches_a_duplicate_and_a_missing_name():
    """The check above fails on a file named twice, on one not named, and on a row twice."""
    rows = [
        ("`pkg/`", "`a.py` (one), `b.py`, `a.py` again"),
        ("`pkg/sub/`", "`c.py`"),
        ("`top.txt`", "the top file"),
    ]
    named = _covers(["pkg/a.py", "pkg/b.py", "pkg/sub/c.py", "pkg/d.py", "top.txt"], rows)
    assert named["pkg/a.py"] == ["row 0 a.py", "row 0 a.py"]  # twice: refused
    assert named["pkg/d.py"] == []  # not named: refused
    assert named["pkg/sub/c.py"] == ["row 1 c.py"] and named["top.txt"] == ["row 2"]
    assert len(_layout_rows("## Layout\n\n| path | what |\n| --- | --- |\n| `x` | y |\n")) == 1


def test_quick_start_works_under_pep_668():
    """The README's first two shell blocks (what a newcomer pastes into one terminal) install
    into a virtual environment and use it: Debian's own pip refuses to install outside one."""
    root = Path(__file__).resolve().parents[2]
    quick = (root / "README.md").read_text().split("## Quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```sh\n(.*?)```", quick, re.S)
    assert len(blocks) >= 2
    first, second = blocks[0], blocks[1]
    steps = [c.strip() for c in first.replace("\n", " ").split("&&")]
    venv = next(i for i, c in enumerate(steps) if re.fullmatch(r"python3 -m venv \S+", c))
    env = steps[venv].split()[-1]
    activate = steps.index(f". {env}/bin/activate")
    pip = next(i for i, c in enumerate(steps) if c.startswith("pip install"))
    assert venv < activate < pip, steps
    assert any("python3-venv" in c for c in steps[:venv]), "Debian ships venv separately"
    assert second.strip().startswith(f". {env}/bin/activate && ")
