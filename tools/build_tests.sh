#!/usr/bin/env bash
# Build the C++ unit tests under AddressSanitizer and UndefinedBehaviorSanitizer (float-cast-overflow included;
# any report aborts the test) in build/sanitize. install.sh builds them once (the install builds everything the
# suite runs); test.sh calls this again, which rebuilds only what changed since (nothing after a fresh install).
# Built at -O0: the AutoDiff templates compile in half the time (measured: 155 s against 206-250 s for the whole
# build at -O1), for 30 s more of ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O0 -g1" \
      -DHPFVVA_BUILD_TESTS=ON -DHPFVVA_SANITIZE=ON >/dev/null
cmake --build build/sanitize "$@"
