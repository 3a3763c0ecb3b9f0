"""Write the antipodal-circle scenarios of scenarios/antipodal/: N vehicles evenly on a circle, each flying to the
point opposite, every one avoiding the others (the standard multi-agent test of the collision-avoidance
literature, e.g. van den Berg et al., "Reciprocal n-body collision avoidance", 2011).

    python tools/make_antipodal.py          # rewrites scenarios/antipodal/*.toml (N = 2, 4, 8 at radius 6;
                                            # 10 spherical vehicles at radius 4 and 5: issue 27's swaps)

N = 16 is run by bench/antipodal.py (a minute or more per model; not part of the regression).
"""

from __future__ import annotations

import math
from pathlib import Path

OUT = Path(__file__).resolve().parent.parent / "scenarios" / "antipodal"
CIRCLE = 6.0  # radius of the circle the vehicles start on
RADIUS = 0.3  # each vehicle's radius (a pair must stay 0.6 apart)
MODELS = {
    "spherical": ("v", "theta", "phi"),
    "fixed_wing": ("v", "gamma", "psi"),
}


# Denser circles of spherical vehicles (issue 27: 8 of 10 arrived at radius 5 before the default turn_speed;
# two rested on the singular set): (N, circle radius).
DENSE = ((10, 4.0), (10, 5.0))


def name(n: int, model: str, circle: float = CIRCLE) -> str:
    tail = "" if circle == CIRCLE else f"-r{circle:g}"
    return f"antipodal-{n:02d}-{model.replace('_', '-')}{tail}"


def scenario(n: int, model: str, circle: float = CIRCLE) -> str:
    tail = "" if circle == CIRCLE else f"-r{circle:g}"
    lines = [
        f"# {n} {model.replace('_', '-')} vehicles evenly on a circle of radius {circle:g}, each flying to the",
        "# antipode while avoiding every other (each treats the others as moving spheres, replanned 5 times a",
        "# second, with the pass-right tie-break). Written by tools/make_antipodal.py.",
        f'name = "antipodal-{n}-{model.replace("_", "-")}{tail}"',
        "",
        "[world]",
        "dims = 2",
        "lower = [-9.0, -9.0]",
        "upper = [9.0, 9.0]",
        "resolution = 0.25",
        'boundary = "obstacle"',
        "",
        "[simulation]",
        "t_end = 40.0",
        "output_dt = 0.05",
        "goal_tolerance = 0.3",
        "stop_on_arrival = true",
        "",
        "[expect]",
        'status = "converged"',
        f"min_separation_min = {2 * RADIUS:g}",
        "final_distance_max = 0.3",
    ]
    s0, s1, s2 = MODELS[model]
    for k in range(n):
        a = 2 * math.pi * k / n
        x, y = circle * math.cos(a), circle * math.sin(a)
        heading = a + math.pi
        state = (f"{{ {s0} = 0.5, {s1} = 1.5707963267948966, {s2} = {heading:.15g} }}" if model == "spherical"
                 else f"{{ {s0} = 0.5, {s1} = 0.0, {s2} = {heading:.15g} }}")
        lines += [
            "",
            "[[vehicles]]",
            f'name = "v{k}"',
            f'model = "{model}"',
            f"position = [{x:.12g}, {y:.12g}, 1.0]",
            f"state = {state}",
        ]
        if model == "fixed_wing":
            lines.append("control = { F_T = 0.0, F_N = 9.81, sigma = 0.0 }")
        lines += [
            f"radius = {RADIUS:g}",
            "avoid = true",
            "replan_rate = 5.0",
            "[vehicles.field]",
            'type = "harmonic"',
            f"goal = [{-x:.12g}, {-y:.12g}]",
            "goal_radius = 0.3",
            "speed = 1.0",
            "slow_radius = 1.0",
            "[vehicles.controller]",
            "k_u = 5.0",
            "k_lambda = 2.0",
        ]
        if model == "fixed_wing":
            lines.append("feed_forward = true")
    return "\n".join(lines) + "\n"


def write(out: Path, sizes: tuple[int, ...] = (2, 4, 8), dense: bool = True) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for model in MODELS:
        for n in sizes:
            path = out / f"{name(n, model)}.toml"
            path.write_text(scenario(n, model))
            paths.append(path)
    if dense:
        for n, circle in DENSE:
            path = out / f"{name(n, 'spherical', circle)}.toml"
            path.write_text(scenario(n, "spherical", circle))
            paths.append(path)
    return paths


def main() -> None:
    write(OUT)


if __name__ == "__main__":
    main()
