#!/usr/bin/env bash
# Installs everything hpfvva needs on Debian 12 (as root): the system libraries (Eigen, SuiteSparse/CHOLMOD,
# SUNDIALS, googletest, OpenBLAS, HYPRE with OpenMPI, OctoMap; Chromium and its driver for the browser test of
# view.html), a virtual environment in .venv and the package itself, built from source.
# Set PYTHON to choose the interpreter for the environment (default: python3).
set -euo pipefail
cd "$(dirname "$0")"

APT_PACKAGES=(build-essential cmake ninja-build pkg-config python3 python3-venv python3-dev
              libeigen3-dev libsuitesparse-dev libsundials-dev libgtest-dev libopenblas0-pthread
              libhypre-dev libopenmpi-dev openmpi-bin liboctomap-dev chromium chromium-driver)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "install.sh: missing system packages (${missing[*]}); run as root or install them with apt-get" >&2
    exit 1
  fi
  echo "install.sh: installing ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q ".[test]"
echo "install.sh: hpfvva installed in $(pwd)/.venv ($(.venv/bin/hpfvva --version))"
# The C++ unit tests test.sh runs, built once here under ASan/UBSan (build/sanitize; test.sh rebuilds what changed).
echo "install.sh: building the C++ unit tests (build/sanitize)"
bash tools/build_tests.sh >/dev/null
echo "install.sh: done"
