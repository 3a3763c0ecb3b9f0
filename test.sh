#!/usr/bin/env bash
# The whole test suite: C++ unit tests (ctest), then pytest. Run after install.sh.
set -euo pipefail
cd "$(dirname "$0")"
PY=${HPFVVA_PYTHON:-.venv/bin/python}
cmake -S . -B build/tests -G Ninja -DCMAKE_BUILD_TYPE=Release -DHPFVVA_BUILD_TESTS=ON >/dev/null
cmake --build build/tests
ctest --test-dir build/tests --output-on-failure
"$PY" -m pytest -q
# The scenario regression: every bundled scenario against its [expect] table.
"$(dirname "$PY")/hpfvva" batch scenarios --check --no-plots -o build/batch
