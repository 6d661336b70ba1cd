"""The interactive 3D viewer: the figure's content, bad input, and the page in a real browser."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from uavfire.bench import run
from uavfire.config import compose
from uavfire.results import ResultStore
from uavfire.view import DIV_ID, Flight, hover_intervals, mission_figure, position_at, select, state_at
from uavfire.view.__main__ import main as view_main

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
PLANNERS = ("astar", "improved_astar")


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    """One simulated day of the small city (seed 0) planned by two planners."""
    out = tmp_path_factory.mktemp("view") / "res"
    for p in PLANNERS:
        run(compose(["city=small", f"planner={p}", "days=1", "reps=1", f"out={out}"]))
    return out


def a_fire(results: Path) -> int:
    m = ResultStore(results).load("missions")
    ok = m[(m["status"] == "ok")].groupby("fire_id")["planner"].nunique()
    return int(ok[ok == len(PLANNERS)].index[-1])


def test_hover_intervals_and_states():
    # climb 10 m, hover 4 s at the top, fly 10 m east
    traj = np.array([[0.0, 0, 0, 0], [2.0, 0, 0, 10], [6.0, 0, 0, 10], [7.0, 10, 0, 10]])
    (h,) = hover_intervals(traj)
    assert h[:2] == (2.0, 6.0) and np.allclose(h[2], [0, 0, 10])
    f = Flight("x", "p", 0, "r", "ok", np.zeros(3), ready_s=-1.0, flown=traj, grid=np.zeros((0, 4)), hovers=[h])
    assert [state_at(f, t) for t in (-2.0, -0.5, 1.0, 3.0, 6.5, 9.0)] == \
        ["on the ground", "ground hold", "climbing", "hover-wait", "level", "on station"]
    assert np.allclose(position_at(traj, 1.0), [0, 0, 5]) and np.allclose(position_at(traj, 99.0), [10, 0, 10])
    assert hover_intervals(traj[[0, 1, 3]]) == []


def test_figure_holds_the_mission(results):
    fire = a_fire(results)
    store = ResultStore(results)
    v = select(store, "small", 0, fire, grid_path=True)
    legs = store.load("legs")
    legs = legs[(legs["seed"] == 0) & (legs["fire_id"] == fire)]
    assert len(v.flights) == len(legs) == 2 * len(PLANNERS)
    assert v.fire_m is not None  # the stored config reproduces the burning voxel
    fig = mission_figure(v, frames=30)
    names = [t.name or "" for t in fig.data]
    (mesh,) = [t for t in fig.data if t.type == "mesh3d"]
    n = len(mesh.x) // 8
    assert n > 0 and len(mesh.x) == 8 * n and len(mesh.i) == 12 * n
    assert np.allclose(mesh.intensity, np.repeat(mesh.z[4::8], 8)[: len(mesh.intensity)])  # coloured by height
    assert {"base", "fire", "stand-off goal", "UAVs"} <= set(names)
    for p in PLANNERS:
        lines = [t for t in fig.data if t.type == "scatter3d" and t.mode == "lines" and t.name.startswith(f"{p} ·")]
        assert len(lines) == 4  # two UAVs, flown and grid path each
    assert fig.layout.scene.aspectmode == "data"
    assert len(fig.frames) == 30 and len(fig.layout.sliders[0].steps) == 30
    # the UAV markers start at the base and end at their stand-off goals
    first, last = fig.frames[0].data[0], fig.frames[-1].data[0]
    assert np.allclose(np.c_[first.x, first.y], v.base_m[:2], atol=3.0)
    goals = np.array([f.goal_m for f in v.flights])
    assert np.allclose(np.c_[last.x, last.y, last.z], goals, atol=0.5 * 5.0 * np.sqrt(3) + 1e-6)


def test_cli_writes_one_self_contained_file(results, tmp_path):
    out = tmp_path / "mission.html"
    assert view_main([str(results), "--city", "small", "--seed", "0", "--fire", str(a_fire(results)),
                      "--planner", "astar", "--out", str(out)]) == 0
    html = out.read_text()
    assert f'id="{DIV_ID}"' in html
    assert not re.search(r"<script[^>]+src=", html)  # plotly.js is inlined: opens offline
    assert "improved_astar" not in html
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.html"]


@pytest.mark.parametrize("args, named", [
    (["--city", "large", "--seed", "0", "--fire", "0"], r"--city='large'.*cities: small"),
    (["--city", "small", "--seed", "7", "--fire", "0"], r"--seed=7.*seeds: 0"),
    (["--city", "small", "--seed", "0", "--fire", "999"], r"--fire=999.*fires: 0"),
    (["--city", "small", "--seed", "0", "--fire", "0", "--planner", "rrt_star"],
     r"--planner='rrt_star'.*planners: astar, improved_astar"),
])
def test_absent_city_seed_fire_or_planner_names_what_is_there(results, tmp_path, capsys, args, named):
    out = tmp_path / "mission.html"
    assert view_main([str(results), *args, "--out", str(out)]) == 2
    assert re.search(named, capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_bad_out_and_results_exit_2(results, tmp_path, capsys):
    base = ["--city", "small", "--seed", "0", "--fire", "0"]
    assert view_main([str(results), *base, "--out", str(tmp_path)]) == 2
    assert view_main([str(results), *base, "--out", str(tmp_path / "m.png")]) == 2
    assert view_main([str(tmp_path / "nothing"), *base, "--out", str(tmp_path / "m.html")]) == 2
    assert view_main([str(results), *base, "--frames", "1", "--out", str(tmp_path / "m.html")]) == 2
    assert "--frames=1" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not (CHROMIUM.is_file() and CHROMEDRIVER.is_file()),
                    reason="Debian's chromium and chromium-driver are not installed (.ci/run installs them)")
def test_page_renders_and_slider_moves_the_uavs_in_chromium(results, tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    page = tmp_path / "mission.html"
    assert view_main([str(results), "--city", "small", "--seed", "0", "--fire", str(a_fire(results)),
                      "--frames", "40", "--grid-path", "--out", str(page)]) == 0
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
              "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update",
              "--disable-sync", "--window-size=1400,1100", f"--user-data-dir={tmp_path / 'profile'}"):
        opts.add_argument(a)
    driver = webdriver.Chrome(options=opts, service=Service(str(CHROMEDRIVER)))
    try:
        driver.get(page.as_uri())
        wait = WebDriverWait(driver, 60)
        # rendered: plotly has laid the figure out and the 3D scene has a WebGL canvas of real size
        wait.until(lambda d: d.execute_script(
            f"const g = document.getElementById('{DIV_ID}'); return !!(g && g._fullLayout && g._fullLayout.scene);"))
        canvas = wait.until(lambda d: d.find_element(By.CSS_SELECTOR, f"#{DIV_ID} .gl-container canvas"))
        assert canvas.size["width"] > 400 and canvas.size["height"] > 300
        assert driver.execute_script("const c = document.querySelector('.gl-container canvas');"
                                     "return !!(c.getContext('webgl') || c.getContext('webgl2'));") is True
        traces = driver.execute_script(f"return document.getElementById('{DIV_ID}').data.map(t => [t.type, t.name]);")
        kinds = {tuple(t) for t in traces}
        assert ("mesh3d", "buildings") in kinds and ("scatter3d", "UAVs") in kinds and ("scatter3d", "fire") in kinds
        for p in PLANNERS:
            assert any(t == "scatter3d" and n.startswith(f"{p} ·") for t, n in traces)
        uav = [n for _, n in traces].index("UAVs")
        js_pos = (f"const t = document.getElementById('{DIV_ID}')._fullData[{uav}];"
                  "return [t.x, t.y, t.z].map(a => Array.from(a));")
        before = np.array(driver.execute_script(js_pos), dtype=float)

        # drag the slider's handle three quarters of the way along its rail, as a user would
        rail = driver.find_element(By.CSS_SELECTOR, f"#{DIV_ID} .slider-rail-rect")
        grip = driver.find_element(By.CSS_SELECTOR, f"#{DIV_ID} .slider-grip-rect")
        ActionChains(driver).click_and_hold(grip).move_to_element_with_offset(rail, int(rail.size["width"] * 0.25), 0) \
            .release().perform()
        wait.until(lambda d: d.execute_script(f"return document.getElementById('{DIV_ID}')._fullLayout.sliders[0].active;") > 0)
        active = driver.execute_script(f"return document.getElementById('{DIV_ID}')._fullLayout.sliders[0].active;")
        assert 20 <= active <= 39
        wait.until(lambda d: not np.allclose(np.array(d.execute_script(js_pos), dtype=float), before, equal_nan=True))
        after = np.array(driver.execute_script(js_pos), dtype=float)
        frame = driver.execute_script(f"const g = document.getElementById('{DIV_ID}');"
                                      f"const f = g._transitionData._frames[{active}].data[0];"
                                      "return [f.x, f.y, f.z].map(a => Array.from(a));")
        assert np.allclose(after, np.array(frame, dtype=float))  # the markers are the frame the slider shows
        assert np.nanmax(np.abs(after - before)) > 20.0  # the UAVs have flown away from the base
        shot = Path(os.environ.get("UAVFIRE_SCREENSHOT", tmp_path / "viewer.png"))
        shot.parent.mkdir(parents=True, exist_ok=True)
        assert driver.save_screenshot(str(shot))
        print(f"viewer screenshot: {shot}")
    finally:
        driver.quit()
        shutil.rmtree(tmp_path / "profile", ignore_errors=True)
