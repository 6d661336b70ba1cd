"""Bad input is refused up front: exit 2, a message naming the key, the value and what is
allowed, and nothing written (no results, no cities file, no empty output directory).

The cases drive the real entry points: ``uavfire.bench.main`` (Hydra, in process, as
``python -m uavfire.bench`` runs it), ``python -m uavfire.movingai`` and
``python -m uavfire.city``.
"""

from __future__ import annotations

import dataclasses
import math
import re
import subprocess
import sys
import typing

import pytest

from uavfire import bench
from uavfire.city import __main__ as city_cli
from uavfire.city import config as city_config
from uavfire.config import Config, compose, resolve
from uavfire.errors import ConfigError
from uavfire.fire.config import FireConfig
from uavfire.fleet.config import FleetConfig
from uavfire.io.movingai import MapFormatError, check_size
from uavfire.planners import PLANNER_CONFIGS
from uavfire.uav import UAVSpec


def run_bench(*args) -> int:
    """``python -m uavfire.bench ARGS`` in this process; returns the exit status."""
    old = sys.argv
    sys.argv = ["uavfire.bench", *args]
    bench._composed = False  # one process per command in real use
    try:
        bench.cli()
        return 0
    except SystemExit as exc:
        return exc.code
    finally:
        sys.argv = old


def tree(path):
    """Every file and directory under ``path`` (so an empty directory counts as written)."""
    return sorted(p.relative_to(path) for p in path.rglob("*"))


@pytest.fixture
def refused(tmp_path, monkeypatch, capsys):
    """Run bench with ARGS in an empty directory; assert exit 2, nothing written; return its output."""
    monkeypatch.chdir(tmp_path)

    def go(*args, out="res"):
        before = tree(tmp_path)
        code = run_bench(*args, f"out={out}")
        cap = capsys.readouterr()
        err = cap.err + cap.out  # Hydra prints its own errors on either
        assert code == 2, err
        assert tree(tmp_path) == before, "bad input left files or directories behind"
        return err

    return go


# -- item 6: values that passed the checks and crashed mid-run ------------------------------


@pytest.mark.parametrize(
    "override, allowed",
    [
        ("days=inf", "(0, 365]"),
        ("uav.cruise_mps=inf", "(0, 150]"),
        ("uav.range_m=inf", "(0, 1e+06]"),
        ("fire.standoff_m=inf", "(0, 100]"),
        ("fire.density_radius_m=inf", "(0, 10000]"),
        ("fire.standoff_m=100000", "(0, 100]"),
        ("seed=18446744073709551616", f"[0, {2**63 - 1}]"),
        ("uav.max_pitch_deg=120", "(0, 90]"),
        ("reps=100000", "[1, 10000]"),
        ("fleet.size=1000", "[1, 100]"),
        ("city.commercial_sigma=nan", "(0, 10]"),
    ],
)
def test_out_of_range_value_is_refused(refused, override, allowed):
    err = refused(override)
    key, value = override.split("=")
    assert f"{key}=" in err and "is not allowed" in err and allowed in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "override, needle",
    [("days=abc", "Value 'abc' of type 'str' could not be converted to Float"),
     ("seed=1.5", "could not be converted to Integer"), ("planner=nope", "Could not find 'planner/nope'"),
     ("foo=1", "Could not override 'foo'"), ("fleet.size=two", "could not be converted to Integer")],
)
def test_config_hydra_cannot_compose_is_exit_2_too(refused, override, needle):
    # Hydra reports these itself and would exit 1
    assert needle in refused(override)


def test_last_seed_must_fit_the_int64_column(refused):
    err = refused(f"seed={2**63 - 1}", "reps=2")
    assert "reps=2 is not allowed" in err and "seed + reps - 1" in err


def test_move_set_beyond_its_cap_is_refused_before_the_city_is_written(refused):
    # found when the airspace was built, after the city's buildings file was written
    err = refused("uav.max_pitch_deg=60", "motion.reach=3", "days=1", "reps=1")
    assert "motion.reach=3 is not allowed; it gives 266 moves at uav.max_pitch_deg=60.0" in err


def test_city_that_cannot_hold_its_clusters(refused):
    # 8 m lots cut into 2 x 2 house plots of 4 m leave nothing inside the 2.5 m setbacks
    err = refused("city.lot_m=8", "city.block_m=80", "city.cell_m=2")
    assert "city.lot_m=8.0 is not allowed" in err and "single_storey" in err and "lot_m > 10 m" in err
    err = refused("city.clusters.0.lots=100000")
    assert "city.clusters[0].lots=100000 is not allowed" in err and "cannot fit" in err


def test_input_error_found_after_the_city_is_built_is_still_exit_2(refused):
    # only the built city shows that no ground column keeps 1 km from every building
    err = refused("city.base_clearance_m=1000", "days=1", "reps=1")
    assert "city.base_clearance_m=1000.0 is not allowed" in err and "give a smaller clearance" in err
    # ... or that no rescue-suitable building reaches into a 230-240 m band
    err = refused("city.band_min_m=230", "days=1", "reps=1")
    assert "fire.commercial_min_height_m" in err and "city.band_min_m=230.0" in err


def numeric_fields(obj):
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        t = hints[f.name]
        if t in (int, float) or t in (typing.Optional[int], typing.Optional[float]):
            yield f.name, t


def schema_instances():
    """One valid instance of every config dataclass (the defaults, or the small preset)."""
    cfg = resolve(compose(["planner=astar"]))
    yield "", cfg
    yield "uav.", cfg.uav
    yield "fire.", cfg.fire
    yield "fleet.", cfg.fleet
    yield "city.", cfg.city
    yield "motion.", cfg.motion
    for name, cls in PLANNER_CONFIGS.items():
        yield "planner.", cls()


@pytest.mark.parametrize("prefix, obj", list(schema_instances()), ids=lambda v: type(v).__name__ if v else "")
def test_every_numeric_key_is_finite_and_bounded(prefix, obj):
    fields = list(numeric_fields(obj))
    assert fields
    for name, t in fields:
        bad = [2**70, -(2**70)] if t in (int, typing.Optional[int]) else [math.nan, -math.inf, 1e300, -1e300]
        if name == "on_station_s":  # .inf is documented: the station is held for good
            bad = [math.nan, -math.inf, 1e300]
        for v in bad:
            with pytest.raises(ConfigError, match=re.escape(f"{prefix}{name}={v!r} is not allowed")) as e:
                dataclasses.replace(obj, **{name: v})
            assert "must be" in str(e.value)


@pytest.mark.parametrize("field, v", [("radius_m", math.inf), ("x_m", math.nan), ("lots", 0)])
def test_cluster_fields_are_bounded(field, v):
    small = resolve(compose([])).city
    clusters = [dataclasses.replace(small.clusters[0], **{field: v}), *small.clusters[1:]]
    with pytest.raises(ConfigError, match=rf"city\.clusters\[0\]\.{field}={v!r} is not allowed"):
        dataclasses.replace(small, clusters=clusters)


# -- item 7: sizes checked before allocating ----------------------------------------------


def test_grid_beyond_the_voxel_cap_is_refused_with_estimate_and_cap(refused):
    # today: a 41.9 TiB MemoryError traceback after the config checks passed
    err = refused("city.cell_m=0.001")
    assert "city.cell_m=0.001 is not allowed" in err
    assert "2400000 x 2400000 x 250000" in err and "GiB for a run" in err and "the cap is 400,000,000 voxels" in err


def test_city_extent_beyond_the_voxel_cap_is_refused(refused):
    # a legal cell, but an extent (each side within its range) whose grid is past the cap
    err = refused("city.width_m=100000", "city.depth_m=100000")
    assert "city.cell_m=5.0 is not allowed; the grid 100000 x 100000 x 250 m at 5 m is 20000 x 20000 x 50" in err
    assert "20,000,000,000 voxels" in err and "give a larger cell or a smaller city" in err


def test_grid_beyond_available_memory_is_refused():
    small = resolve(compose([])).city
    with pytest.raises(ConfigError, match=r"city\.cell_m=5\.0 .*needs about 0\.3 GiB for a run; only 0\.1 GiB"):
        small.check_size(limit_bytes=2**30 // 10)


def test_lot_draw_beyond_its_cap_is_refused(monkeypatch):
    monkeypatch.setattr(city_config, "MAX_CLUSTER_LOTS", 1000)
    with pytest.raises(ConfigError, match=r"city\.lot_m=50\.0 .*4 clusters x 1,444 lots = 5,776 lot draws; the cap is 1,000"):
        resolve(compose([]))


def test_smoothing_spacing_whose_samples_exceed_the_cap_is_refused(refused):
    err = refused("fleet.smooth_spacing_m=1e-6")  # today: runs without bound
    assert "fleet.smooth_spacing_m=1e-06 is not allowed" in err and "[0.01, 100]" in err
    err = refused("uav.range_m=1000000", "fleet.smooth_spacing_m=0.5")
    assert "fleet.smooth_spacing_m=0.5 is not allowed" in err
    assert "2,000,000 samples per flight; the cap is 1,000,000" in err
    # without smoothing the spacing is unused, so it is not held against the run
    c = resolve(compose(["uav.range_m=1000000", "fleet.smooth_spacing_m=0.5", "fleet.smooth=false"]))
    assert c.fleet.smooth_spacing_m == 0.5


def test_fire_rate_times_days_beyond_the_cap_is_refused(refused):
    err = refused("fire.rate_per_day.small=1000", "days=100")
    assert "days=100.0 is not allowed" in err and "fire.rate_per_day.small=1000 x days=100" in err
    assert "expects 100,000 fires" in err and "the cap is 10,000" in err
    err = refused("city.name=metro", "fire.default_rate_per_day=500", "days=30")
    assert "fire.default_rate_per_day=500 x days=30 expects 15,000 fires" in err


def test_movingai_map_beyond_the_voxel_cap_is_refused():
    with pytest.raises(MapFormatError, match=r"x\.3dmap:1: .*is 1,000,000,000,000 voxels \(about .* GiB.*the cap is"):
        check_size("x.3dmap", 1, (10000, 10000, 10000))


# -- item 8: output paths validated before any work ---------------------------------------


@pytest.mark.parametrize("in_the_way", ["_runs", "missions/city=small/planner=astar", "cities/city=small", "legs"])
def test_out_whose_run_directory_is_a_file_is_refused(refused, tmp_path, in_the_way):
    blocker = tmp_path / "res" / in_the_way
    blocker.parent.mkdir(parents=True)
    blocker.write_text("in the way")
    err = refused("reps=1", "days=1")
    assert "out='res' is not allowed" in err and f"{blocker.relative_to(tmp_path)} is a file" in err
    assert "must be a directory" in err


def test_multirun_into_an_out_that_is_a_file_is_refused_before_any_job(tmp_path):
    (tmp_path / "res").write_text("x")
    p = subprocess.run([sys.executable, "-m", "uavfire.bench", "--multirun", "out=res", "seed=0,1", "days=1"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    assert "out='res' is not allowed: res is a file" in p.stderr
    assert tree(tmp_path) == [tmp_path.joinpath("res").relative_to(tmp_path)]


def test_unwritable_out_is_refused(refused):
    err = refused(out="/proc/uavfire-results")
    assert "out='/proc/uavfire-results' is not allowed: /proc is not writable" in err
    err = refused(out="/dev/null")
    assert "out='/dev/null' is not allowed: /dev/null is not a directory" in err


def test_bad_map_or_scen_leaves_no_empty_output_directory(refused, tmp_path, movingai_dir):
    bad = tmp_path / "m.3dmap"
    bad.write_text("voxel 2 2 2\n0 0 9\n")
    err = refused(f"map={bad}")
    assert "m.3dmap:2:" in err
    err = refused(f"map={movingai_dir / 'Simple.3dmap'}", f"scen={tmp_path / 'none.3dscen'}")
    assert "none.3dscen: no such file" in err
    err = refused(f"map={tmp_path}")
    assert "is not a file" in err


def test_map_that_is_a_directory_is_named(tmp_path, movingai_dir):
    d = tmp_path / "d.scen"
    d.mkdir()
    p = movingai(movingai_dir / "arena.map", d)
    assert p.returncode == 2 and "d.scen: is a directory" in p.stderr


def movingai(*args):
    return subprocess.run([sys.executable, "-m", "uavfire.movingai", *map(str, args)], capture_output=True, text=True)


def test_movingai_out_that_is_a_directory_or_unwritable_is_refused_before_any_query(tmp_path, movingai_dir):
    m, s = movingai_dir / "arena.map", movingai_dir / "arena.map.scen"
    (tmp_path / "rows.csv").mkdir()
    (tmp_path / "file").write_text("x")
    before = tree(tmp_path)
    for out, needle in [
        (tmp_path / "rows.csv", "it is a directory; it must name a file"),
        ("/proc/uavfire/rows.csv", "/proc is not writable"),
        (tmp_path / "file" / "rows.csv", "file is a file; it must be a directory"),
    ]:
        p = movingai(m, s, "--out", out)
        assert p.returncode == 2, p.stderr
        assert f"--out='{out}' is not allowed" in p.stderr and needle in p.stderr
        assert "matched=" not in p.stdout  # refused before the first query
    assert tree(tmp_path) == before


def test_movingai_out_in_a_new_directory_is_created(tmp_path, movingai_dir):
    out = tmp_path / "new" / "rows.csv"
    p = movingai(movingai_dir / "arena.map", movingai_dir / "arena.map.scen", "--limit", "3", "--out", out)
    assert p.returncode == 0, p.stderr
    assert out.is_file() and len(out.read_text().splitlines()) == 4


def test_city_cli_out_that_is_a_file_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "f").write_text("x")
    before = tree(tmp_path)
    assert city_cli.main(["out=f"]) == 2
    err = capsys.readouterr().err
    assert "out='f' is not allowed: f is a file; it must be a directory" in err
    assert city_cli.main(["out=/proc/uavfire"]) == 2
    assert "/proc is not writable" in capsys.readouterr().err
    # an input error found while building the city: exit 2 and nothing written either
    assert city_cli.main(["out=res", "city.base_clearance_m=1000"]) == 2
    assert "city.base_clearance_m=1000.0 is not allowed" in capsys.readouterr().err
    assert city_cli.main(["out=res", "map=x.3dmap"]) == 2
    assert "map='x.3dmap' is not allowed" in capsys.readouterr().err
    assert tree(tmp_path) == before


# -- item 10: additions that would only change the run id ---------------------------------


@pytest.mark.parametrize(
    "override, needle",
    [
        ("+foo=1", "+foo=1 is not allowed: Config has no key 'foo'"),
        ("+city.foo=1", "+city.foo=1 is not allowed: CityConfig has no key 'foo'"),
        ("+planner.tie_break=fifo", "+planner.tie_break='fifo' is not allowed: AStarConfig has no key"),
        ("+uav.colour=red", "+uav.colour='red' is not allowed: UAVSpec has no key"),
        ("+city.clusters.0.height_m=50", "+city.clusters[0].height_m=50 is not allowed: ClusterConfig"),
    ],
)
def test_unknown_addition_is_refused(refused, override, needle):
    err = refused(override)
    assert needle in err and "allowed keys:" in err


def test_data_keys_of_a_dict_field_may_be_added():
    c = resolve(compose(["+fire.rate_per_day.metro=3.5"]))
    assert c.fire.rate_for("metro") == 3.5


def test_scen_on_a_city_run_is_refused(refused):
    err = refused("scen=some.scen")
    assert "scen='some.scen' is not allowed" in err and "MovingAI map only" in err


def test_checks_run_when_configs_are_built_in_python():
    # the same checks guard library use, not only the CLIs
    with pytest.raises(ConfigError, match="days=inf"):
        Config(city=None, planner=None, fire=None, days=math.inf)
    with pytest.raises(ConfigError, match="uav.endurance_s=inf"):
        UAVSpec(endurance_s=math.inf)
    with pytest.raises(ConfigError, match="fire.rate_per_day.small=inf"):
        FireConfig(rate_per_day={"small": math.inf})
    with pytest.raises(ConfigError, match="fleet.on_station_s=nan"):
        FleetConfig(on_station_s=math.nan)
    assert FleetConfig(on_station_s=math.inf).on_station_s == math.inf


def test_fire_class_shares_are_checked_before_any_work(refused):
    err = refused("fire.class_shares.commercial_highrise=0.7", "days=1", "reps=1")
    assert "fire.class_shares=" in err and "must sum to 1 (they sum to 1.2)" in err
    err = refused("fire.class_shares.commercial_highrise=1.5", "fire.class_shares.dense_residential=-0.5")
    assert "fire.class_shares.commercial_highrise=1.5 is not allowed" in err and "[0, 1]" in err


def test_unknown_city_base_is_refused(refused):
    err = refused("city.base=corner")
    assert "city.base='corner' is not allowed; allowed: origin | centre" in err
