"""Generate the type stub of hexapilot's extension, hexapilot/_core.pyi, with pybind11-stubgen.

The stub comes from the built extension alone: the package's __init__ is not run (a bare
package module stands in for it), so nothing the Python layer does leaks into the stub, and
the stub imports nothing from ``hexapilot``.

Usage (with the package installed, e.g. ``pip install .``)::

    python tools/gen_stub.py                      # rewrite python/hexapilot/_core.pyi
    python tools/gen_stub.py --output-dir DIR     # write DIR/hexapilot/_core.pyi instead

tools/check_stub.sh regenerates into a temporary directory and diffs (the CI's drift check).
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import shutil
import sys
import tempfile
import types
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
STUB = REPO / "python" / "hexapilot" / "_core.pyi"


def generate(output_dir: Path) -> Path:
    """Write ``output_dir/hexapilot/_core.pyi`` from the importable extension; return its path."""
    spec = importlib.util.find_spec("hexapilot")  # locates the package without running it
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("hexapilot is not importable: install it first (pip install .)")
    package = types.ModuleType("hexapilot")
    package.__path__ = list(spec.submodule_search_locations)
    sys.modules["hexapilot"] = package
    from pybind11_stubgen import main

    argv = sys.argv
    sys.argv = [
        "pybind11-stubgen",
        "hexapilot._core",
        "--exit-code",
        "--output-dir",
        str(output_dir),
    ]
    try:
        main()
    finally:
        sys.argv = argv
    stub = output_dir / "hexapilot" / "_core.pyi"
    # The version is a value of the build, not of the interface: declare only its type.
    text = re.sub(r"^__version__: str = .*$", "__version__: str", stub.read_text(), flags=re.M)
    stub.write_text(text)
    return stub


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--output-dir", type=Path, help="write DIR/hexapilot/_core.pyi (default: the repo's stub)"
    )
    args = parser.parse_args()
    if args.output_dir is not None:
        print(generate(args.output_dir))
        return
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copyfile(generate(Path(tmp)), STUB)
    print(STUB)


if __name__ == "__main__":
    main()
