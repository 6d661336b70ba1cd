"""The results schema: docs/results.md mirrors uavfire.schema, and the dataset reads in other tools."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.dataset as ds
import pytest
from omegaconf import OmegaConf

from uavfire import schema
from uavfire.city.table import COLUMNS as BUILDING_COLUMNS
from uavfire.results import ResultStore

DOC = Path(__file__).resolve().parent.parent / "docs" / "results.md"


def documented(table: str) -> list[tuple[str, str]]:
    """``[(column, type)]`` of a table's section in docs/results.md, in the order written."""
    text = DOC.read_text()
    m = re.search(rf"^## `{table}`.*?$(.*?)(?=^## |\Z)", text, flags=re.S | re.M)
    assert m, f"docs/results.md has no section for {table!r}"
    out = []
    for line in m.group(1).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or not cells[0].startswith("`"):
            continue
        for name in re.findall(r"`([^`]+)`", cells[0]):
            out.append((name, cells[1]))
    return out


@pytest.mark.parametrize("table", sorted(schema.SCHEMAS))
def test_docs_mirror_the_schema_column_by_column(table):
    want = [(f.name, schema.doc_type(f.type)) for f in schema.dataset_schema(table)]
    assert documented(table) == want


def test_cities_schema_holds_the_buildings_table():
    from uavfire.city.osm import EXTRA_COLUMNS

    assert schema.columns("cities") == [*BUILDING_COLUMNS, *EXTRA_COLUMNS, "seed", "config_hash"]


def test_rows_and_files_follow_the_schema():
    r = schema.row("legs", uav=3)
    assert list(r) == schema.columns("legs") and r["uav"] == 3 and r["smoothed"] is False
    with pytest.raises(ValueError, match="unknown column"):
        schema.row("legs", nope=1)
    df = schema.frame("missions", [{"fire_id": 1}], fill=True)
    assert schema.to_arrow("missions", df).schema.equals(schema.MISSIONS)
    with pytest.raises(ValueError, match="missing"):
        schema.to_arrow("missions", df.drop(columns=["length_m"]))
    with pytest.raises(ValueError, match="missing column"):
        schema.frame("missions", [{"fire_id": 1}])


@pytest.fixture(scope="module")
def city_run(tmp_path_factory):
    """A real (small city, astar) run of half a day, and the store it wrote."""
    from uavfire.config import compose, resolve
    from uavfire.experiment import run_experiment

    out = tmp_path_factory.mktemp("res")
    cfg = compose(["city=small", "planner=astar", "days=0.5", "reps=1", f"out={out}"])
    run_experiment(resolve(cfg), OmegaConf.to_container(cfg, resolve=True), ResultStore(out))
    return out


def test_the_dataset_reads_with_pandas_pyarrow_and_duckdb(city_run):
    import duckdb

    store = ResultStore(city_run)
    m = store.load("missions")
    assert len(m) > 0 and m["config_hash"].nunique() == 1 and (m["config_hash"] != "").all()
    # pandas and pyarrow read the hive dataset with its partitions as columns
    pm = pd.read_parquet(city_run / "missions")
    assert sorted(pm.columns) == sorted(schema.dataset_schema("missions").names) and len(pm) == len(m)
    legs = ds.dataset(city_run / "legs", format="parquet", partitioning="hive").to_table()
    assert set(schema.dataset_schema("legs").names) == set(legs.column_names)
    # DuckDB: the query of docs/results.md, legs joined to their missions
    root = str(city_run).replace("'", "''")
    q = duckdb.sql(f"""
        SELECT m.city, m.planner, m.fire_id, any_value(m.n_uav) AS n_uav, count(*) AS legs
        FROM read_parquet('{root}/missions/*/*/*.parquet', hive_partitioning = true) m
        JOIN read_parquet('{root}/legs/*/*/*.parquet', hive_partitioning = true) l USING (run_id, fire_id)
        GROUP BY ALL
    """).df()
    assert len(q) == len(m) and (q["legs"] == q["n_uav"]).all()
    # cities: one file per (city, seed), with its seed and config hash in the rows
    b = store.load("cities")
    assert set(b["city"]) == {"small"} and set(b["seed"]) == {0} and b["config_hash"].nunique() == 1
    assert store.city("small", 0)["id"].is_unique and store.city("small", 1) is None
    c = duckdb.sql(f"SELECT DISTINCT city, seed, config_hash FROM "
                   f"read_parquet('{root}/cities/*/*.parquet', hive_partitioning = true)").df()
    assert len(c) == 1 and c["seed"].iloc[0] == 0


def test_mission_rows_carry_the_fire(city_run):
    """Each mission row names its burning building (joinable to the cities table), the fire's
    class and height and its kind of goal, as the fire stream drew them."""
    from uavfire.city import build_city
    from uavfire.config import compose, resolve
    from uavfire.fire import sample_fires

    store = ResultStore(city_run)
    m = store.load("missions").sort_values("fire_id").reset_index(drop=True)
    assert len(m) > 0
    cfg = resolve(compose(["city=small", "days=0.5"]))
    ev = sample_fires(build_city(cfg.city, 0), cfg.fire, 0, 0.5)
    assert list(m["fire_id"]) == list(ev["fire_id"])
    for c in ("building_id", "building_type", "building_height_m", "fire_class", "fire_height_m", "goal_kind"):
        assert list(m[c]) == list(ev[c]), c
    assert set(m["fire_class"]) <= {"commercial_highrise", "dense_residential"}
    b = store.city("small", 0).set_index("id").loc[m["building_id"]]
    assert list(b["type"]) == list(m["building_type"]) and np.allclose(b["height_m"], m["building_height_m"])
    assert (m["fire_height_m"] < m["building_height_m"]).all()
