"""MovingAI readers and CLI: every shipped scenario must reproduce its optimal length."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

from uavfire.io.movingai import MapFormatError, check_size, read_3dmap, read_3dscen, read_benchmark, read_map, read_scen
from uavfire.movingai import main


def last_line(capsys):
    return capsys.readouterr().out.strip().splitlines()[-1]


def test_every_arena_scenario_matches(movingai_dir, capsys, tmp_path):
    out = tmp_path / "arena.csv"
    rc = main([str(movingai_dir / "arena.map"), str(movingai_dir / "arena.map.scen"), "--out", str(out)])
    line = last_line(capsys)
    assert rc == 0, line
    assert line.startswith("matched=160 total=160 mean_us=")
    df = pd.read_csv(out)
    assert list(df.columns) == ["scenario", "computed", "optimal", "expansions", "time_us"]
    assert len(df) == 160 and (abs(df.computed - df.optimal) <= 1e-3).all()


def test_every_simple3d_scenario_matches(movingai_dir, capsys, tmp_path):
    out = tmp_path / "simple.parquet"
    rc = main([str(movingai_dir / "Simple.3dmap"), str(movingai_dir / "Simple.3dmap.3dscen"), "--out", str(out)])
    line = last_line(capsys)
    assert rc == 0, line
    assert line.startswith("matched=10000 total=10000 ")
    assert len(pd.read_parquet(out)) == 10000


def test_every_and_limit_select_scenarios(movingai_dir, capsys):
    rc = main([str(movingai_dir / "Simple.3dmap"), str(movingai_dir / "Simple.3dmap.3dscen"), "--every", "100", "--limit", "7"])
    assert rc == 0
    assert last_line(capsys).startswith("matched=7 total=7 ")


def test_cli_exits_1_on_a_wrong_optimal_length(movingai_dir, tmp_path):
    scen = tmp_path / "bad.scen"
    lines = (movingai_dir / "arena.map.scen").read_text().splitlines()[:4]
    f = lines[3].split("\t")
    f[-1] = str(float(f[-1]) + 1.0)
    lines[3] = "\t".join(f)
    scen.write_text("\n".join(lines) + "\n")
    p = subprocess.run([sys.executable, "-m", "uavfire.movingai", str(movingai_dir / "arena.map"), str(scen)],
                       capture_output=True, text=True)
    assert p.returncode == 1
    assert p.stdout.strip().splitlines()[-1].startswith("matched=2 total=3 mean_us=")
    assert "mismatch: scenario 2" in p.stdout


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text, needle",
    [
        ("", ":1: empty file"),
        ("voxels 2 2 2\n", ":1: expected 'voxel X Y Z'"),
        ("voxel 2 2\n", ":1: expected 'voxel X Y Z'"),
        ("voxel 2 x 2\n", ":1: expected integers"),
        ("voxel 2 2 2\n0 0 0\n0 0\n", ":3: expected 3 integers"),
        ("voxel 2 2 2\n0 0 2\n", ":2: voxel (0, 0, 2) is outside the declared size 2x2x2"),
        ("voxel 2 2 2\n0 a 1\n", ":2: expected integers"),
        ("voxel 0 2 2\n", ":1: declared size"),
        ("voxel 100000 100000 100000\n", "GiB"),
    ],
)
def test_bad_3dmap_names_file_and_line(tmp_path, text, needle):
    p = write(tmp_path, "m.3dmap", text)
    with pytest.raises(MapFormatError) as e:
        read_3dmap(p)
    assert str(p) in str(e.value) and needle in str(e.value)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("type octile\nheight 2\nwidth 2\nmap\n..\n", ":6: declared height 2 but 1 map rows"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.\n", ":6: row has 1 cells"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n", ":6: unknown terrain ['x']"),
        ("type hex\nheight 2\nwidth 2\nmap\n..\n..\n", "only 'type octile'"),
        ("type octile\nheight two\nwidth 2\nmap\n", "expected integers"),
        ("type octile\nheight 2\n", "truncated header"),
    ],
)
def test_bad_2d_map_names_file_and_line(tmp_path, text, needle):
    p = write(tmp_path, "m.map", text)
    with pytest.raises(MapFormatError) as e:
        read_map(p)
    assert needle in str(e.value)


def test_bad_scenarios(tmp_path):
    m = write(tmp_path, "m.map", "type octile\nheight 2\nwidth 3\nmap\n...\n.T.\n")
    grid = read_map(m)
    assert grid.shape == (1, 2, 3) and grid.occ[0, 1, 1] == 1
    s = write(tmp_path, "m.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t5\t0\t2\n")
    with pytest.raises(MapFormatError, match=r"m.scen:2: goal \(5, 0\) is outside the declared map size 3x2"):
        read_scen(s, grid)
    s = write(tmp_path, "m.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t1\t1\t2\n")
    with pytest.raises(MapFormatError, match=r"m.scen:2: goal \(1, 1, 0\) is inside an obstacle"):
        read_benchmark(m, s)
    s = write(tmp_path, "m.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t0\n")
    with pytest.raises(MapFormatError, match=r"m.scen:2: expected 9 fields"):
        read_scen(s)
    s = write(tmp_path, "m.scen", "version 1\n0\tm.map\t3\t2\t0\t0\t2\t0\tlong\n")
    with pytest.raises(MapFormatError, match="expected a number for optimal length"):
        read_scen(s)
    s3 = write(tmp_path, "m.3dscen", "version 1\nm.3dmap\n0 0 0 1 1\n")
    with pytest.raises(MapFormatError, match=r"m.3dscen:3: expected 'sx sy sz"):
        read_3dscen(s3)


def test_size_check_happens_before_allocation():
    with pytest.raises(MapFormatError, match="only 0.0 GiB are available"):
        check_size("x.3dmap", 1, (1000, 1000, 100), limit_bytes=1000)


def test_cli_bad_input_writes_nothing(tmp_path, movingai_dir):
    out = tmp_path / "rows.csv"
    bad = write(tmp_path, "m.3dmap", "voxel 2 2 2\n0 0 9\n")
    p = subprocess.run([sys.executable, "-m", "uavfire.movingai", str(bad), str(movingai_dir / "Simple.3dmap.3dscen"),
                        "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 2 and "m.3dmap:2:" in p.stderr and not out.exists()
    assert list(tmp_path.iterdir()) == [bad]
    p = subprocess.run([sys.executable, "-m", "uavfire.movingai", str(bad), "x", "--out", str(tmp_path / "r.txt")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "allowed .parquet or .csv" in p.stderr
    p = subprocess.run([sys.executable, "-m", "uavfire.movingai", str(tmp_path / "none.3dmap"), "x"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "no such file" in p.stderr
