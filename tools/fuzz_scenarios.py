#!/usr/bin/env python3
"""The longer fuzz run: mutated bundled scenarios (tests/python/mutations.py) through the installed `hpfvva`
command in processes of their own, so that signals and hangs are seen as such. Prints the outcomes by class.

    python tools/fuzz_scenarios.py --examples 1000 [--seed 1] [--timeout 120]
"""

from __future__ import annotations

import argparse
import collections
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
from mutations import mutated_scenarios, write  # noqa: E402


def classify(res: subprocess.CompletedProcess | None, work: Path, path: Path, out: Path) -> str:
    if res is None:
        return "hang (timeout)"
    if res.returncode < 0:
        return f"signal {-res.returncode}"
    if "Traceback" in res.stderr:
        return "traceback"
    if res.returncode not in (0, 1, 2):
        return f"exit {res.returncode}"
    extra = {p.name for p in work.iterdir()} - {"fuzz.toml", "out"}
    if extra:
        return "wrote outside OUT"
    if res.returncode == 2:
        lines = res.stderr.strip().splitlines()
        if len(lines) != 1 or str(path) not in lines[0]:
            return "exit 2 without one line naming the file"
        if out.exists():
            return "exit 2 left output"
        return "exit 2 (bad input)"
    return f"exit {res.returncode}" + (" (ran)" if res.returncode == 0 else " (failure reported)")


def main() -> None:
    from hypothesis import HealthCheck, given, seed, settings

    ap = argparse.ArgumentParser()
    ap.add_argument("--examples", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=120.0)
    args = ap.parse_args()
    exe = shutil.which("hpfvva") or str(Path(sys.executable).with_name("hpfvva"))
    counts: collections.Counter = collections.Counter()
    examples: dict[str, str] = {}

    @seed(args.seed)
    @settings(max_examples=args.examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(case=mutated_scenarios())
    def one(case):
        base, doc = case
        with tempfile.TemporaryDirectory() as d:
            work = Path(d)
            path = write(doc, work, base)
            out = work / "out"
            cmd = "plan" if doc.get("command") == "plan" else "run"
            try:
                res = subprocess.run([exe, cmd, str(path), "-o", str(out), "--no-plots"], capture_output=True,
                                     text=True, timeout=args.timeout, cwd=work, stdin=subprocess.DEVNULL)
            except subprocess.TimeoutExpired:
                res = None
            c = classify(res, work, path, out)
            counts[c] += 1
            if c not in examples and res is not None:
                examples[c] = (res.stderr.strip().splitlines() or [""])[-1][:150]

    t0 = time.perf_counter()
    one()
    n = sum(counts.values())
    print(f"{n} mutated scenarios in {time.perf_counter() - t0:.0f} s (seed {args.seed}):")
    for c, k in counts.most_common():
        print(f"  {k:5d}  {c}    e.g. {examples.get(c, '')}")


if __name__ == "__main__":
    main()
