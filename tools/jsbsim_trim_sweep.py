"""Write the JSBSim trim sweeps hpfvva ships (python/hpfvva/data/jsbsim/<aircraft>.json): straight and level flight
trimmed by JSBSim's own trim at every airspeed from 15 to 90 m/s (1 m/s apart, 300 m above sea level), with the
throttle, angle of attack, drag, lift and thrust at each, the mass, and the trimmable range (the lowest trimmed speed
is the stall speed hpfvva's v_min is taken from). tests/python/test_jsbsim.py checks that the shipped tables are
what this writes.

    python tools/jsbsim_trim_sweep.py                 # c172p, pa28, J3Cub
    python tools/jsbsim_trim_sweep.py c172p --check   # compare, write nothing (exit 1 on a difference)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hpfvva.jsbsim_plant import identify

OUT = Path(__file__).resolve().parent.parent / "python" / "hpfvva" / "data" / "jsbsim"
AIRCRAFT = ["c172p", "pa28", "J3Cub"]


def text(aircraft: str) -> str:
    return json.dumps(identify(aircraft), indent=1) + "\n"


def main() -> int:
    args = [a for a in sys.argv[1:] if a != "--check"]
    check = "--check" in sys.argv[1:]
    bad = 0
    for name in args or AIRCRAFT:
        fresh, path = text(name), OUT / f"{name}.json"
        if check:
            same = path.is_file() and path.read_text() == fresh
            print(f"{path.name}: {'up to date' if same else 'differs'}")
            bad += not same
        else:
            OUT.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp")
            tmp.write_text(fresh)
            tmp.replace(path)
            print(f"wrote {path}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
