#!/usr/bin/env bash
# All tests: the C++ unit tests (ctest, including a short run of the microbenchmarks) and the
# Python tests (pytest) against the installed package. Run from anywhere after `pip install .`.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build/ctest -DHEXAPILOT_TESTS=ON -DHEXAPILOT_BENCH=ON -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build/ctest -j"$jobs"
ctest --test-dir build/ctest --output-on-failure -j"$jobs"
python -m pytest tests/python -q -p no:cacheprovider
