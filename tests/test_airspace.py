"""The paper's take-off point and a contested airspace, end to end.

- ``city.base: origin`` on a UAV whose range cannot reach every fire: those fires are
  ``infeasible`` rows that say so, the others fly (never a crash, never a drop).
- ``experiment=paper_origin``: the paper sweep from the origin, in its own directory.
- ``experiment=contested``: a shared pool, 4 UAVs per fire and a fire every 10 minutes give
  overlapping missions and real conflicts; the independent checker finds no violation in
  the stored sorties, for ``resolve`` and for ``sipp``, and the report tabulates both.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from uavfire.check import main as check_main
from uavfire.report import make_report
from uavfire.results import ResultStore

REPO = Path(__file__).resolve().parent.parent


def bench(*args, cwd):
    p = subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd,
                       timeout=1800)
    assert p.returncode == 0, p.stderr[-3000:]
    return p


def test_paper_origin_is_the_paper_sweep_from_the_origin_in_its_own_directory():
    """The same jobs and settings as ``experiment=paper`` but the base (and the directory):
    the paper's take-off point is one experiment away, and its runs never mix with the
    centre-based sweep's."""
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode
    from omegaconf import OmegaConf

    from uavfire.config import CONF_MODULE, register

    register()
    with initialize_config_module(config_module=CONF_MODULE, version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        paper, origin = (OmegaConf.to_container(loader.load_configuration("config", [f"experiment={e}"],
                                                                          RunMode.MULTIRUN))
                         for e in ("paper", "paper_origin"))
    assert (paper["city"]["base"], paper["out"]) == ("centre", "results/paper")
    assert (origin["city"]["base"], origin["out"]) == ("origin", "results/paper_origin")
    assert origin["hydra"]["sweeper"]["params"] == paper["hydra"]["sweeper"]["params"]
    for d in (paper, origin):
        d["city"].pop("base"), d.pop("out"), d["hydra"].pop("overrides"), d["hydra"].pop("job"), d["hydra"].pop("runtime")
    assert origin == paper


@pytest.mark.slow
def test_origin_base_beyond_range_gives_infeasible_rows(tmp_path):
    # from the grid origin the small city's goals lie 1.2-2.3 km away in a straight line (their
    # flown paths 1.3-2.0 km on seed 0); a 3 km range (1.5 km each way) reaches only some of them:
    # of the first day's two fires, one (one day, not two: the searches from the corner are long)
    out = tmp_path / "res"
    bench("city=small", "city.base=origin", "planner=astar", "uav.range_m=3000", "days=1", "reps=1", f"out={out}",
          cwd=tmp_path)
    m = ResultStore(out).load("missions")
    assert len(m) > 0 and set(m["start_x"]) == {0} and set(m["start_y"]) == {0}
    far = m[m["status"] == "infeasible"]
    assert len(far) > 0 and far["message"].str.contains("exceeds range uav.range_m=3000").all()
    assert (m["status"] == "ok").any()
    ok = m[m["status"] == "ok"]
    legs = ResultStore(out).load("legs")
    flown = legs[legs["fire_id"].isin(ok["fire_id"])]
    assert (flown["length_m"] + flown["return_length_m"] <= 3000 + 1e-6).all()


@pytest.fixture(scope="module")
def contested(tmp_path_factory):
    """Both fleet methods of the contested experiment on the small city (a shorter period for SIPP)."""
    out = tmp_path_factory.mktemp("contested")
    bench("experiment=contested", "fleet.method=resolve", "seed=0", "days=0.1", f"out={out}", cwd=out)
    bench("experiment=contested", "fleet.method=sipp", "seed=0", "days=0.05", f"out={out}", cwd=out)
    return out


@pytest.mark.slow
def test_contested_airspace_has_real_conflicts_and_no_violation(contested):
    store = ResultStore(contested)
    m = store.load("missions")
    assert set(m["fleet_method"]) == {"resolve", "sipp"} and (m["n_uav"] == 4).all()
    res = m[m["fleet_method"] == "resolve"]
    assert res["conflicts"].sum() > 0 and (res["waits"] + res["altitude_shifts"]).sum() > 0
    assert (m["status"] == "ok").any() and (m["separation_violations"] == 0).all()
    # the independent checker, over every stored sortie (out, on station, home)
    assert check_main([str(contested)]) == 0


@pytest.mark.slow
def test_contested_missions_overlap_and_the_report_shows_both_methods(contested):
    from uavfire.report import tables

    store = ResultStore(contested)
    legs = store.load("legs")
    over = tables.overlapping(tables.mission_windows(legs))
    assert over.sum() >= 2  # at least one pair of missions in the air at once
    rep = make_report(contested)
    a = pd.read_csv(rep / "airspace.csv").set_index("fleet_method")
    assert set(a.index) == {"resolve", "sipp"}
    assert a.loc["resolve", "conflicts"] > 0 and (a["separation_violations"] == 0).all()
    assert (a["overlapping"] > 0).any() and (a["missions"] > 0).all()
    m = store.load("missions")
    r = m[m["fleet_method"] == "resolve"]
    assert a.loc["resolve", "conflicts"] == pytest.approx(r["conflicts"].mean())
    assert a.loc["resolve", "altitude_shifts"] == pytest.approx(r["altitude_shifts"].mean())
    assert "Airspace: conflicts, waits and altitude shifts" in (rep / "report.md").read_text()


def test_overlap_of_mission_windows():
    from uavfire.report import tables

    legs = pd.DataFrame({"run_id": ["r"] * 5 + ["s"], "fire_id": [0, 0, 1, 2, 3, 0],
                         "status": ["ok"] * 6, "takeoff_s": [0.0, 5.0, 100.0, 300.0, 350.0, 120.0],
                         "back_s": [50.0, 120.0, 200.0, 400.0, 360.0, 130.0]})
    over = tables.overlapping(tables.mission_windows(legs))
    # fire 0 (0-120 s) overlaps fire 1 (100-200 s); 2 (300-400 s) contains 3; run s is alone
    assert over.to_dict() == {("r", 0): True, ("r", 1): True, ("r", 2): True, ("r", 3): True, ("s", 0): False}
    legs.loc[2, "takeoff_s"] = 130.0  # fire 1 now starts after fire 0 is back
    over = tables.overlapping(tables.mission_windows(legs))
    assert not over[("r", 0)] and not over[("r", 1)] and over[("r", 2)]
