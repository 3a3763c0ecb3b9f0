"""docs/img/paper: the figures docs/paper.md shows, written from a fresh batch of the paper scenarios.

    python tools/paper_figures.py      # flies scenarios/paper (hpfvva batch, with plots) and copies the figures

Each PNG carries, in a text chunk `hpfvva-run`, the scenario it was drawn from and that run's status and final
distance (and kinematic deviation where there is one); tests/python/test_docs_numbers.py fails when a fresh run of
that scenario disagrees with them (status exactly, numbers to 2%), or when docs/paper.md shows a figure this
tool does not write."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image
from PIL.PngImagePlugin import PngInfo

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "img" / "paper"
KEY = "hpfvva-run"
# docs/img/paper/<name> <- <scenario>/<plot> of `hpfvva batch scenarios/paper`
FIGURES = {
    "fig14-20-position.png": ("fig14-20-fixed-wing-line", "position.png"),
    "fig14-20-controls.png": ("fig14-20-fixed-wing-line", "controls.png"),
    "fig21-trajectories.png": ("fig21-24-antipodal", "trajectories_3d.png"),
    "fig22-separation.png": ("fig21-24-antipodal", "separation.png"),
    "fig25-trajectory.png": ("fig25-29-spherical-target", "trajectory_3d.png"),
    "fig32-controls.png": ("fig30-33-spherical-bounded", "controls.png"),
    "fig34-trajectory.png": ("fig34-37-spiral-search", "trajectory_3d.png"),
    "fig42-controls.png": ("fig38-42-spiral-noise", "controls.png"),
    "fig45-paths.png": ("fig43-45-kinematic-vs-dynamic", "trajectory_xy.png"),
    "fig46-paths.png": ("fig46-matched-start", "trajectory_xy.png"),
    "fig47-trajectory.png": ("fig47-48-underactuated", "trajectory_3d.png"),
}


def provenance(summary: dict, scenario: str) -> dict:
    """What a figure's run said: the scenario, its status and final distance, the kinematic deviation."""
    dev = (summary.get("field") or {}).get("kinematic_deviation") if isinstance(summary.get("field"), dict) else None
    return {"scenario": scenario, "status": summary["status"], "final_distance": summary["final_distance"],
            "kinematic_deviation": dev}


def read(png: Path) -> dict | None:
    with Image.open(png) as im:
        text = im.info.get(KEY)
    return json.loads(text) if text else None


def main() -> int:
    hpfvva = Path(sys.executable).with_name("hpfvva")
    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run([str(hpfvva), "batch", str(ROOT / "scenarios" / "paper"), "-o", tmp],
                             capture_output=True, text=True)
        if res.returncode != 0:
            print(res.stdout + res.stderr, file=sys.stderr)
            return 1
        OUT.mkdir(parents=True, exist_ok=True)
        for name, (scenario, plot) in FIGURES.items():
            summary = json.loads((Path(tmp) / scenario / "summary.json").read_text())
            info = PngInfo()
            info.add_text(KEY, json.dumps(provenance(summary, scenario)))
            partial = OUT / (name + ".tmp")
            with Image.open(Path(tmp) / scenario / plot) as im:
                im.save(partial, format="PNG", pnginfo=info)
            partial.replace(OUT / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
