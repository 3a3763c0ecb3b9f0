#!/usr/bin/env bash
# Regenerates the type stubs of the compiled module (python/hpfvva/_core/*.pyi) from the installed build.
# tests/python/test_stubs.py fails when the shipped stubs differ from what this produces.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${HPFVVA_PYTHON:-.venv/bin/python}
tmp=$(mktemp -d)
"$PY" -m pybind11_stubgen hpfvva._core -o "$tmp" >/dev/null
rm -rf python/hpfvva/_core
cp -r "$tmp/hpfvva/_core" python/hpfvva/_core
rm -rf "$tmp"
echo "stubs -> python/hpfvva/_core/"
