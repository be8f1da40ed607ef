"""The 3-D view (view.html): what it is built from, checked against the model, and the page
itself in a real browser (headless Chromium, skipped where there is none)."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cell.detour import law_record
from jaxpallet.model.energy import power
from jaxpallet.model.geometry import CellSpec, clearances
from jaxpallet.model.kinematics import forward_kinematics
from jaxpallet.model.pallet import case_box
from jaxpallet.plan import view
from jaxpallet.plan.api import Result, plan_of
from jaxpallet.report.view import pallet_page, transfer_view
from jaxpallet.spec import from_config

pytest.importorskip("plotly", reason="the view needs plotly (jaxpallet[view])")


@pytest.fixture(scope="module")
def small_pallet(robot):
    """One layer of two cases with its cell, every transfer on the 3-4-5 law (cheap, and
    each a real motion of the model)."""
    spec = from_config(jp.PalletSpec, {"layers": 1, "rows": 1, "columns": 2}, "pallet")
    moves, _ = jp.transfers(robot, spec, CellSpec())
    plan = jp.run_plan(name="pallet", M=8, samples=300)
    return spec, [(t, law_record(plan, robot, t.task, t.cell, "poly345"), None) for t in moves]


@pytest.fixture(scope="module")
def views(robot, small_pallet):
    spec, moves = small_pallet
    return [transfer_view(robot, t, rec, z, spec) for t, rec, z in moves]


def test_robot_points_are_the_model_kinematics(robot):
    q = np.random.default_rng(0).uniform([-3.0, 0.4, 1.5, -3.0], [3.0, 2.2, 3.9, 3.0], size=(7, 4))
    pts = view.robot_points(robot, q)
    np.testing.assert_allclose(pts["tool"], np.asarray(forward_kinematics(robot, jnp.asarray(q)))[:, :3], atol=1e-12)
    g = robot.geometry
    length = lambda a, b: np.linalg.norm(pts[a] - pts[b], axis=-1)
    np.testing.assert_allclose(length("S", "E"), float(g.big_arm_length), rtol=1e-12)
    np.testing.assert_allclose(length("E", "W"), float(g.forearm_length), rtol=1e-12)
    np.testing.assert_allclose(length("S", "D"), float(g.drive_arm_length), rtol=1e-12)
    np.testing.assert_allclose(pts["F"] - pts["D"], pts["E"] - pts["S"], atol=1e-12)  # the parallelogram S-E-F-D
    np.testing.assert_allclose(pts["column"][:, 2], float(g.shoulder_height))
    np.testing.assert_allclose(pts["S"][:, 2], float(g.shoulder_height))  # the shoulder turns with θ1 at its radius
    np.testing.assert_allclose(np.hypot(pts["S"][:, 0], pts["S"][:, 1]), float(g.shoulder_radius), rtol=1e-12)
    np.testing.assert_allclose(np.arctan2(pts["S"][:, 1], pts["S"][:, 0]), np.angle(np.exp(1j * q[:, 0])), atol=1e-12)
    lines = view.link_lines(pts)
    assert lines.shape == (7, 3 * len(view.LINKS), 3) and np.isnan(lines[:, 2::3]).all() and np.isfinite(lines[:, 0::3]).all()
    np.testing.assert_allclose(lines[:, -2], pts["tool"])  # the page takes the tool point from here


def test_a_views_frames_follow_the_motion(robot, small_pallet, views):
    spec, moves = small_pallet
    t, rec, _ = moves[0]
    v = views[0]
    assert v.frames[0] == 0.0 and v.frames[-1] == pytest.approx(float(t.task.duration)) and len(v.frames) == view.FRAMES
    np.testing.assert_allclose(v.robot[0, -2], np.asarray(t.task.start)[:3], atol=1e-9)  # the tool at the move's ends
    np.testing.assert_allclose(v.robot[-1, -2], np.asarray(t.task.end)[:3], atol=1e-9)
    np.testing.assert_allclose(v.path[[0, -1]], np.stack([t.task.start, t.task.end])[:, :3], atol=1e-9)
    # the carried box hangs under the tool point, turned by the tool's yaw
    top = v.carried[:, 4:].mean(axis=1)  # corners 4..7 are the top face
    np.testing.assert_allclose(top, v.robot[:, -2], atol=1e-12)
    assert np.ptp(v.carried[0, :, 2]) == pytest.approx(t.cell.carried[2]) == pytest.approx(spec.case[2])  # the case
    assert [r[0] for r in v.table[:5]] == ["mechanical", "copper", "friction", "dissipation", "total"]
    assert v.table[4][4] == pytest.approx(rec.total, rel=1e-9)


def test_power_colours_show_consumed_red_and_regenerated_blue(robot, small_pallet, views):
    _, moves = small_pallet
    t, rec, _ = moves[0]
    v = views[0]
    q = Result(robot, t.task, plan_of(rec), rec).motion(v.path_t)
    p = power(robot, q.q[:, :3], q.qd[:, :3], q.qdd[:, :3], payload=float(t.task.payload))
    np.testing.assert_allclose(v.path_power, np.sum(np.asarray(p.shaft + p.copper), axis=-1), rtol=1e-9, atol=1e-6)
    assert v.path_power.max() > 0 > v.path_power.min()  # the 3-4-5 law brakes at its end: both kinds are drawn
    limit = float(np.max(np.abs(v.path_power)))
    red, white, blue = (view.power_colour(x, limit) for x in (limit, 0.0, -limit))
    assert red[0] > 150 > red[2] and blue[2] > 150 > blue[0] and min(white) > 240
    consumed = view.power_colour(0.3 * limit, limit)
    assert consumed[0] > consumed[2]


def test_obstacles_are_the_cells_and_the_closest_approach_is_exact(robot, small_pallet, views):
    spec, moves = small_pallet
    for (t, rec, _), v in zip(moves, views, strict=True):
        expected = list(t.cell.obstacles) + ([case_box(spec, t.placement)] if t.leg == "loaded" else [])
        assert [o["name"] for o in v.obstacles] == [b.name for b in expected]
        for o, b in zip(v.obstacles, expected, strict=True):
            np.testing.assert_allclose(o["corners"], b.corners(), atol=1e-12)
        kinds = {o["name"]: o["kind"] for o in v.obstacles}
        assert kinds["pallet board"] == "board" and kinds["conveyor"] == "conveyor"
        if t.leg == "loaded":
            assert kinds[case_box(spec, t.placement).name] == "next"  # where the carried case goes: drawn, not an obstacle
        # the closest approach: the exact clearance of the carried box at the path's sample nearest an obstacle
        cell = t.cell.arrays()
        q = Result(robot, t.task, plan_of(rec), rec).motion(jnp.asarray([v.closest["t"]])).q
        x = np.asarray(forward_kinematics(robot, q))[0]
        gaps = np.asarray(clearances(cell, (x[0], x[1], x[2]), x[3], exact=True))
        assert v.closest["distance"] == pytest.approx(float(gaps.min()), abs=1e-9)
        np.testing.assert_allclose(v.closest["point"], x[:3], atol=1e-9)
        # ... no closer than the dense check of the record, and within a centimetre of it (241 samples against its grid)
        dense = float(rec.limits.limits["clearance"].peak[0])
        assert dense - 1e-9 <= v.closest["distance"] <= dense + 0.01


def test_page_is_self_contained_and_states_its_size(tmp_path, robot, small_pallet, views):
    spec, moves = small_pallet
    path = pallet_page(tmp_path, robot, spec, moves, [])
    text = path.read_text()
    assert path.name == "view.html" and "<script src=" not in text and "http://" not in text.split("<script>", 2)[-1]
    data = json.loads(re.search(r'<script id="data" type="application/json">(.*?)</script>', text, re.S).group(1))
    assert [v["name"] for v in data["views"]] == [t.key for t, _, _ in moves] and data["picker"] == "move"
    assert 3e6 < path.stat().st_size < 8e6  # plotly.js (about 4.6 MB) and the four transfers


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_view_cli_rebuilds_a_folder_and_names_a_bad_one(tmp_path, robot):
    result = jp.optimize(robot, jp.load_task("paper"), law="poly345")
    folder = result.save(tmp_path / "run")
    done = subprocess.run([sys.executable, "-m", "jaxpallet.view", str(folder)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert Path(done.stdout.strip()) == folder / "view.html" and (folder / "view.html").stat().st_size > 3e6
    bad = subprocess.run([sys.executable, "-m", "jaxpallet.view", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "neither a pallet run" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


# ----------------------------------------------------------------------------- in a real browser

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BROWSER_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync",
]  # fmt: skip


def magenta_centre(png: bytes) -> np.ndarray:
    """The pixel centroid (x, y) of the tool point's marker (:data:`view.TOOL_COLOUR`)."""
    import io

    from matplotlib import image

    rgb = image.imread(io.BytesIO(png), format="png")[..., :3]
    mask = (rgb[..., 0] > 0.85) & (rgb[..., 1] < 0.25) & (rgb[..., 2] > 0.85)
    assert mask.sum() > 10, "the tool point's marker is not on the screenshot"
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()])


@pytest.mark.slow  # a whole job, a peer solver or a browser: make test-slow
@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium here (Debian's chromium package; .ci/run installs it)")
def test_page_in_headless_chromium(tmp_path, robot, small_pallet):
    playwright = pytest.importorskip("playwright.sync_api", reason="the browser test drives Chromium with playwright")
    spec, moves = small_pallet
    path = pallet_page(tmp_path, robot, spec, moves, [])
    errors: list[str] = []
    with playwright.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 900})
        # the page draws with software WebGL: 6 s to load alone, 14 s beside three busy cores,
        # over 30 s beside CI's other worker; so each wait is for the page's state, not its speed
        page.set_default_timeout(240_000)
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(path.as_uri(), wait_until="domcontentloaded")
        page.wait_for_function("document.body.dataset.ready === '1'")
        names = page.evaluate("document.getElementById('view3d').data.map(t => t.name)")
        assert names[:2] == ["robot", "tool point"] and {"board", "conveyor", "next"} <= set(names), names
        # play advances the time shown
        page.click("#play")
        page.wait_for_function("Number(document.body.dataset.frame) > 5")
        page.click("#play")
        assert float(page.evaluate("document.body.dataset.time")) > 0.0
        assert page.inner_text("#clock").startswith("t = ") and not page.inner_text("#clock").startswith("t = 0.000")
        # the move picker switches moves (the second is the return: its summary says so)
        page.select_option("#picker", "1")
        page.wait_for_function("document.body.dataset.view === '1'")
        assert page.inner_text("#summary").startswith(moves[1][0].key) and page.evaluate("document.body.dataset.frame") == "0"
        # seen from above (orthographic, y up on the screen), the tool point's pixel moves as the geometry says
        page.select_option("#picker", "0")
        page.wait_for_function("document.body.dataset.view === '0'")
        page.evaluate(
            "Plotly.relayout('view3d', {'scene.camera': {eye: {x: 0, y: 0, z: 3}, up: {x: 0, y: 1, z: 0}, "
            "center: {x: 0, y: 0, z: 0}, projection: {type: 'orthographic'}}})"
        )
        shots = []
        for frame in (0, view.FRAMES - 1):
            page.eval_on_selector("#time", f"(e) => {{ e.value = '{frame}'; e.dispatchEvent(new Event('input')); }}")
            page.wait_for_function(f"document.body.dataset.frame === '{frame}'")
            page.wait_for_timeout(300)
            shots.append(page.locator("#view3d").screenshot())
        browser.close()
    assert errors == [], errors
    moved = magenta_centre(shots[1]) - magenta_centre(shots[0])
    start, end = (np.asarray(x)[:2] for x in (moves[0][0].task.start, moves[0][0].task.end))
    expected = np.array([end[0] - start[0], -(end[1] - start[1])])  # screen y grows downwards
    cosine = float(moved @ expected / (np.linalg.norm(moved) * np.linalg.norm(expected)))
    assert np.linalg.norm(moved) > 50 and cosine > math.cos(math.radians(10)), (moved, expected)
