"""Output folders written by jaxpallet 0.1.0 before the typed records (checked in under
tests/data/v0.1.0: an ``experiment=smoke`` optimize folder and a four-order sweep) still
load, and resume without searching again."""

import json
import shutil
from pathlib import Path

import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config, run

OLD = Path(__file__).parent / "data" / "v0.1.0"
SWEEP = [
    "experiment=sweep_m", "search=gradient", "sweep=best", "limits=none", "sweep.buckets=[8]", "sweep.report_samples=1000",
    "sweep.evolution_max_order=null", "search.refine.iterations=15", "search.refine.sign_widths=[1.0]",
    "search.refine.abs_widths=[1.0]", "sweep.warm_refine.iterations=10",
]  # fmt: skip


def test_an_old_optimize_folder_loads_and_resumes(tmp_path, capsys):
    folder = shutil.copytree(OLD / "optimize", tmp_path / "optimize")
    old = {r["name"]: r for r in json.loads((folder / "results.json").read_text())["trajectories"]}
    r = jp.load_result(folder, run="M0=5 smoke")
    assert r.total == old["M0=5 smoke"]["energy"]["sum"]["total"] and r.record.search_info.stop is jp.StopReason.MAX_GENERATIONS
    assert r.record.limits == jp.load_result(folder, run="M0=5 smoke").record.limits and r.feasible
    records = run(compose_config(["experiment=smoke", f"output_dir={folder}", "figures=false"]))
    assert capsys.readouterr().out.count("resumed from") == 2
    assert [x.total for x in records] == [old[x.name]["energy"]["sum"]["total"] for x in records]


def test_an_old_sweep_resumes_where_it_stopped(tmp_path):
    folder = shutil.copytree(OLD / "sweep", tmp_path / "sweep")
    before = (folder / "sweep.jsonl").read_text()
    run(compose_config([*SWEEP, "sweep.stop=7", f"output_dir={folder}"]))
    lines = (folder / "sweep.jsonl").read_text()
    assert lines.startswith(before)  # the old orders kept as they were, byte for byte
    records = [json.loads(line) for line in lines.splitlines()]
    assert [r["M"] for r in records] == [3, 4, 5, 6, 7] and records[-1]["started_from"] == 6
    assert records[-1]["energy"]["sum"]["total"] <= records[-2]["energy"]["sum"]["total"] * (1 + 1e-12)
    assert {r["fingerprint"] for r in records} == {records[0]["fingerprint"]}
    with pytest.raises(jp.ConfigError, match="holds a sweep of another configuration"):
        run(compose_config([*SWEEP, "seed=1", "sweep.stop=7", f"output_dir={folder}"]))
