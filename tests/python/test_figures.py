"""Issue 31: the cross-track error against closed forms, the figure audit catching each defect it names, and the
figures of runs passing it (the regression in test.sh audits every bundled scenario's: `batch --audit-figures`)."""

from __future__ import annotations

import math

import hpfvva
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from conftest import SCENARIOS  # noqa: E402
from hpfvva.cross_track import cross_track, to_line, to_orbit, to_polyline, to_spiral  # noqa: E402
from hpfvva.figure_audit import audit  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

finite = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(finite, finite, finite, st.floats(0.1, 10))
def test_the_distance_to_a_polyline_is_the_least_over_its_segments_closed_form(x, y, z, length):
    # an L-shaped path: (0,0,0) -> (length,0,0) -> (length,length,0)
    path = np.array([[0.0, 0.0, 0.0], [length, 0.0, 0.0], [length, length, 0.0]])
    d = to_polyline(np.array([[x, y, z]]), path)[0]

    def seg(a, b):  # the foot of the perpendicular, clamped, in closed form per segment
        t = np.clip(np.dot([x, y, z] - a, b - a) / np.dot(b - a, b - a), 0, 1)
        return np.linalg.norm(np.array([x, y, z]) - (a + t * (b - a)))

    assert d == pytest.approx(min(seg(path[0], path[1]), seg(path[1], path[2])), rel=1e-12, abs=1e-12)


def test_line_orbit_and_spiral_distances_are_their_closed_forms():
    assert to_line(np.array([[3.0, 0.0, 4.0]]), np.zeros(3), np.array([1.0, 0.0, 0.0]))[0] == pytest.approx(4.0)
    assert to_orbit(np.array([[0.0, 5.3, 2.0]]), np.zeros(2), 5.0, 1.6)[0] == pytest.approx(math.hypot(0.3, 0.4))
    # on the spiral r = s theta / (2 pi): theta = pi / 2 gives r = s / 4 (and s / 4 + s on the next turn)
    s = 2.0
    on = np.array([[0.0, s / 4, 1.0], [0.0, s / 4 + s, 1.0], [0.0, s / 4 + 0.3, 1.0]])
    assert np.allclose(to_spiral(on, np.zeros(2), s, 1.0), [0.0, 0.0, 0.3])


def test_the_crosswind_line_s_cross_track_settles_at_the_offset_docs_wind_md_derives():
    # docs/wind.md: blind to a 30% crosswind the line field settles d = tan((pi/2) asin(0.3) / (pi/3)) off it
    res = hpfvva.run(hpfvva.load_scenario(SCENARIOS / "wind" / "crosswind-line-uncompensated.toml"))
    d, what = cross_track(res.runs[0])
    assert what == "the reference line"
    assert d[-1] == pytest.approx(math.tan((math.pi / 2) * math.asin(0.3) / (math.pi / 3)), rel=1e-4)


def _figure(**kw):
    fig, ax = plt.subplots(figsize=(6, 4))
    x = np.linspace(0, 10, 200)
    ax.plot(x, np.sin(x), label="a curve")
    return fig, ax


def test_the_audit_finds_each_defect_and_passes_a_clean_figure():
    fig, ax = _figure()
    ax.legend(loc="upper right")
    ax.set_title("clean")
    fig.tight_layout()
    assert audit(fig) == []
    plt.close(fig)
    fig, ax = _figure()
    ax.set_title("$\\mathdefault{10^{-4}}$")
    assert any("literally as mathtext" in p for p in audit(fig))
    plt.close(fig)
    fig, ax = _figure()
    fig.text(0.98, 0.5, "a label that runs off the right edge of the figure")
    assert any("outside the figure" in p for p in audit(fig))
    plt.close(fig)
    fig, ax = _figure()
    ax.text(5, 0.0, "first text")
    ax.text(5.1, 0.0, "second text")
    assert any("text over text" in p for p in audit(fig))
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.full(100, 1.0), np.linspace(0, 1, 100), label="points under the legend")
    ax.set_xlim(0, 1.2)
    ax.legend(loc="center right", fontsize=14)
    assert any("legend over" in p for p in audit(fig))
    plt.close(fig)


def test_compare_unconstrained_flies_the_same_flight_without_the_box(tmp_path):
    sc = hpfvva.load_scenario(SCENARIOS / "paper" / "fig30-33-spherical-bounded.toml")
    sc.simulation.t_end = 10.0
    res = hpfvva.run(sc)
    run = res.runs[0]
    free = run.unconstrained
    assert free is not None and free.scenario.simulation.compare_unconstrained is False
    bounded = np.max(np.abs(run.control))
    assert bounded <= 0.4 + 1e-9 < np.max(np.abs(free.control))  # the box held, and without it exceeded
    s = res.summary()["unconstrained"]
    assert s["max_abs_control"]["u1"] == pytest.approx(float(np.max(np.abs(free.control[:, 0]))))
    # the same plan, the same start: they agree until the first bound is met
    first = int(np.argmax(np.any(np.abs(run.control) >= 0.4 - 1e-9, axis=1)))
    assert first > 0 and np.allclose(run.control[:first], free.control[:first], atol=1e-6)
    problems: list[str] = []
    res.write(tmp_path / "o", view=False, audit=problems)
    assert problems == []
