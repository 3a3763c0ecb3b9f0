#!/usr/bin/env bash
# The whole test suite: C++ unit tests (ctest, under ASan/UBSan), pytest, the scenario regression.
# Run after install.sh. Each part's wall time is printed as it ends, and pytest prints its 15 slowest tests.
set -euo pipefail
cd "$(dirname "$0")"
PY=${HPFVVA_PYTHON:-.venv/bin/python}
JOBS=$(nproc)
part() { printf 'test.sh: %-34s %4d s\n' "$1" $((SECONDS - start)); start=$SECONDS; }
start=$SECONDS
# The C++ unit tests under AddressSanitizer and UndefinedBehaviorSanitizer (tools/build_tests.sh): install.sh has
# built them; this rebuilds what changed since (everything, 70 to 160 s, in a tree install.sh has not built). The
# optimised core is what pytest below exercises, through the module.
bash tools/build_tests.sh
part "C++ build (sanitizers)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/sanitize --output-on-failure -j "$JOBS" -E '^Multigrid'
# The multigrid tests start OpenMPI, whose own allocations at MPI_Init are never freed (LeakSanitizer reports
# them from its dlopen-ed components): the same sanitizers without the leak check.
ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/sanitize --output-on-failure -j "$JOBS" -R '^Multigrid'
part "ctest"
# pytest on every core (pytest-xdist, the slowest test files started first); the tests that measure wall time
# after it, alone.
"$PY" -m pytest -q -n "$JOBS" --dist worksteal -m "not serial" --durations=15
part "pytest (parallel)"
"$PY" -m pytest -q -m serial --durations=5
part "pytest (serial)"
# The scenario regression: every bundled scenario against its [expect] table, and every figure it writes through
# the figure audit (no mathtext printed literally, no text outside the figure or over other text, no legend over
# the data: python/hpfvva/figure_audit.py).
"$(dirname "$PY")/hpfvva" batch scenarios --check --audit-figures --no-view -o build/batch
part "scenario regression"
