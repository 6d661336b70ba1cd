"""Logging and progress: the logging module everywhere, quiet and verbose, sweep n/N and ETA, a run's lines."""

from __future__ import annotations

import ast
import io
import json
import logging
import subprocess
import sys
from pathlib import Path

import pytest

from uavfire import log as ulog

PACKAGE = Path(__file__).resolve().parent.parent / "uavfire"


def bench(*args, cwd):
    return subprocess.run([sys.executable, "-m", "uavfire.bench", *args], capture_output=True, text=True, cwd=cwd)


def test_no_module_prints():
    """Every line a module emits goes through logging (check.py's report writes to the stream it is given;
    help text is printed)."""
    found = []
    for p in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "print":
                kw = {k.arg: k.value for k in node.keywords}
                if p.name == "check.py" and isinstance(kw.get("file"), ast.Name) and kw["file"].id == "out":
                    continue
                if node.args and isinstance(node.args[0], ast.Name) and node.args[0].id == "__doc__":
                    continue  # a command's help text
                found.append(f"{p.relative_to(PACKAGE.parent)}:{node.lineno}")
    assert not found, f"print() instead of logging: {found}"


def _capture(level="INFO"):
    out, err = io.StringIO(), io.StringIO()
    ulog.configure(level=level)
    root = logging.getLogger()
    root.handlers[0].stream, root.handlers[1].stream = out, err
    return out, err


def test_info_to_stdout_plain_and_errors_to_stderr_prefixed():
    out, err = _capture()
    lg = logging.getLogger("uavfire.x")
    lg.info("done: 1 run(s)")
    lg.debug("hidden")
    lg.warning("careful")
    lg.error("bad %s", "key")
    assert out.getvalue() == "done: 1 run(s)\n"
    assert err.getvalue() == "warning: careful\nerror: bad key\n"
    out, err = _capture("WARNING")  # -q
    lg.info("quiet")
    assert out.getvalue() == ""
    out, err = _capture("DEBUG")  # -v
    lg.debug("shown")
    assert out.getvalue() == "debug: [uavfire.x] shown\n"


def test_progress_lines_when_not_on_a_terminal(caplog):
    caplog.set_level(logging.INFO)
    p = ulog.Progress(range(5), 5, "small seed 0 astar", unit="fire", interval_s=0.0, tty=False)
    for i in p:
        if i == 1:
            p.failed()
    lines = [r.getMessage() for r in caplog.records]
    # one line after each fire but the last (the run's own summary follows it)
    assert len(lines) == 4
    assert lines[0].startswith("small seed 0 astar: 1/5 fires, 0 failed, 0 s elapsed, ETA ")
    assert lines[-1].startswith("small seed 0 astar: 4/5 fires, 1 failed")
    caplog.clear()
    list(ulog.Progress(range(5), 5, "x", interval_s=3600.0, tty=False))
    assert not caplog.records  # nothing between two intervals


def test_durations_and_eta():
    assert ulog.duration(4.4) == "4 s" and ulog.duration(200) == "3 min 20 s" and ulog.duration(7500) == "2 h 05 min"
    assert ulog.eta(10.0, 0, 5) == "?" and ulog.eta(10.0, 2, 5) == "15 s"


def test_cli_quiet_and_verbose(tmp_path):
    # a command that fails: the error is on stderr whatever the verbosity; -q drops the info lines
    p = subprocess.run([sys.executable, "-m", "uavfire.report", "-q", str(tmp_path / "none")], capture_output=True,
                       text=True)
    assert p.returncode == 2 and p.stderr.startswith("error: ") and p.stdout == ""


def test_sweep_reports_jobs_done_of_total_failures_and_eta(tmp_path, movingai_dir):
    args = ["--multirun", f"map={movingai_dir / 'Simple.3dmap'}", "fleet.size=1", "missions=2", "reps=1",
            "seed=0,1", "days=1,-1", f"out={tmp_path}"]
    p = bench(*args, cwd=tmp_path)
    assert p.returncode == 1, p.stdout + p.stderr
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("sweep:")]
    assert lines[0] == "sweep: 4 jobs"
    done = [ln for ln in lines if " jobs done" in ln]
    assert [ln.split()[1] for ln in done] == ["1/4", "2/4", "3/4", "4/4"]
    assert "ETA" in done[0] and done[-1].split(", ")[1] == "2 failed"
    assert "sweep: 2 job(s) failed" in p.stderr
    sweep = next((tmp_path / "_hydra" / "multirun").iterdir())
    assert json.loads((sweep / "_progress" / "sweep.json").read_text())["jobs"] == 4
    # quiet: warnings and errors only, Hydra's own lines too
    q = bench(*args, "hydra/job_logging=quiet", "hydra/hydra_logging=quiet", cwd=tmp_path)
    assert q.returncode == 1 and q.stdout == "", q.stdout
    assert "sweep: 2 job(s) failed" in q.stderr


def test_verbose_through_hydra(tmp_path, movingai_dir):
    args = [f"map={movingai_dir / 'Simple.3dmap'}", "fleet.size=1", "missions=2", "reps=1", f"out={tmp_path}"]
    p = bench(*args, "hydra.verbose=[uavfire.experiment]", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "debug: [uavfire.experiment]" in p.stdout and "done: 1 run(s) written" in p.stdout
    p = bench(*args, "hydra/job_logging=quiet", f"out={tmp_path}/b", cwd=tmp_path)
    assert p.returncode == 0 and p.stdout == "", p.stdout
