"""The Hydra config tree and app."""

import json
from pathlib import Path

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.io.configs import CONFIG_DIR
from jaxpallet.plan.runs import plan_runs

EXPERIMENTS = sorted(p.stem for p in (CONFIG_DIR / "experiment").glob("*.yaml"))
SEARCHES = sorted(p.stem for p in (CONFIG_DIR / "search").glob("*.yaml"))
TRAJECTORIES = sorted(p.stem for p in (CONFIG_DIR / "trajectory").glob("*.yaml"))


@pytest.mark.parametrize("experiment", EXPERIMENTS)
def test_every_experiment_composes_and_plans(experiment):
    cfg = compose_config([f"experiment={experiment}"])
    if cfg.job == "optimize":
        plans = plan_runs(cfg)
        assert plans and all(p.samples >= 8 for p in plans)


@pytest.mark.parametrize("group", ["search", "trajectory"])
def test_every_preset_composes(group):
    for name in SEARCHES if group == "search" else TRAJECTORIES:
        cfg = compose_config([f"{group}={name}"])
        baseline, *rest = plan_runs(cfg)  # the 3-4-5 baseline, then the configured run (none when it is 3-4-5)
        assert baseline.law == "poly345" and baseline.search is None
        if group == "search":
            [plan] = rest
            assert plan.law == "fourier" and plan.search.name == name and plan.M == cfg.trajectory.M
        else:
            assert [p.law for p in rest] == ([] if name == "poly345" else [cfg.trajectory.law])
            assert all((p.search is None) == p.polynomial for p in rest)


def test_command_line_overrides():
    cfg = compose_config(["trajectory.M=20", "search=ga_paper", "task=paper"])
    baseline, plan = plan_runs(cfg)
    assert baseline.law == "poly345" and plan.M == 20 and plan.search.name == "ga_paper"
    assert plan.search.population_size == 50 and plan.samples == 1000


def test_paper_experiment_plans_its_runs():
    plans = plan_runs(compose_config(["experiment=paper"]))
    assert [(p.law, p.M, p.search and p.search.name) for p in plans] == [
        ("poly345", None, None),
        ("poly4567", None, None),
        ("fourier", 8, "ga_paper"),
        ("fourier", 600, "ga_paper"),
        ("fourier", 8, "best"),
        ("fourier", 600, "best"),
        ("fourier", 20, "gradient_jerk"),
    ]
    assert plans[3].samples == 4800  # 8 samples per half-period of harmonic 600
    # The paper's GA runs as in the paper, enforcing no limit; the strongest searches run
    # under the robot's defaults, and one with a jerk bound too.
    enforced = [(p.limits.speed, p.limits.torque, p.limits.rms, p.limits.jerk_vs_345) for p in plans]
    assert enforced[2] == enforced[3] == (False, False, False, None)
    assert enforced[4] == enforced[5] == (True, True, True, None)
    assert enforced[6] == (True, True, True, 2.0)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["trajectory.M=2"], r"trajectory\.M = 2 must be a whole number >= 3"),
        (["search=cma", "search.population_size=1"], r"search\.population_size = 1 must be"),
        (["trajectory.samples=4"], r"trajectory\.samples = 4 must be a whole number >= 8"),
    ],
)
def test_bad_run_settings(overrides, message):
    with pytest.raises(jp.ConfigError, match=message):
        plan_runs(compose_config(overrides))


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke")
    results = run(compose_config(["experiment=smoke", f"output_dir={out}"]))
    return out, results


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_smoke_run_writes_valid_results(smoke):
    out, _ = smoke
    results = json.loads((out / "results.json").read_text())
    runs = {r["name"]: r for r in results["trajectories"]}
    assert set(runs) == {"3-4-5", "M0=5 smoke"}
    fourier = runs["M0=5 smoke"]
    for r in runs.values():
        for field in jp.ENERGY_FIELDS:
            assert len(r["energy"]["per_joint"][field]) == 3
            assert r["energy"]["sum"][field] == pytest.approx(sum(r["energy"]["per_joint"][field]), rel=1e-12)
        assert len(r["jerk"]["peak"]) == 3 and len(r["jerk"]["rms"]) == 3
        assert r["boundary_error"] < 1e-9
        assert {"compile_s", "run_s", "wall_s", "programs", "cache_hits", "trace_s"} <= set(r["time"])
    assert runs["3-4-5"]["energy"]["sum"]["total"] == pytest.approx(1095.42, abs=0.01)
    assert fourier["law"] == "fourier" and fourier["M"] == 5 and fourier["search"]["name"] == "ga_paper"
    assert fourier["seed"] == 0 and fourier["evaluations"] == 8 * 4 and fourier["generations"] == 3
    assert fourier["stop_reason"] == "max_generations" and fourier["strategy"] == "SimpleGA" and fourier["started_from"] == "poly345"
    red = fourier["reduction_vs_baseline"]
    base = runs["3-4-5"]["energy"]["sum"]
    assert red["total_pct"] == pytest.approx(100 * (1 - fourier["energy"]["sum"]["total"] / base["total"]))
    assert red["dissipation_pct"] == pytest.approx(100 * (1 - fourier["energy"]["sum"]["dissipation"] / base["dissipation"]))
    assert (out / "table16.md").read_text().startswith("| motion law |") and "dissipation vs baseline %" in (out / "table16.md").read_text()
    assert (out / "table16.csv").read_text().splitlines()[0].startswith("motion law,total J")
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert len(figures) == 9 and all((out / "figures" / f).stat().st_size > 10_000 for f in figures)
    page = (out / "view.html").read_text()  # the 3-D view of both runs (view=true with the figures)
    assert '"name":"3-4-5"' in page and '"name":"M0=5 smoke"' in page and '"picker":"run"' in page


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_rerun_resumes(smoke, capsys):
    out, first = smoke
    again = run(compose_config(["experiment=smoke", f"output_dir={out}"]))
    assert capsys.readouterr().out.count("resumed from") == 2
    assert [(r.name, r.energy.sum, r.time) for r in first] == [(r.name, r.energy.sum, r.time) for r in again]


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_terminal_table_fits_120_columns(smoke, capsys):
    out, _ = smoke
    run(compose_config(["experiment=smoke", f"output_dir={out}"]))
    table = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert len(table) >= 4 and max(len(line) for line in table) <= 120
    rows = {line.split(" | ")[0][2:]: line.split(" | ") for line in table}
    assert rows["M0=5 smoke"][2].startswith("-")  # a saving is a negative change, as in every table


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_changed_settings_are_not_resumed(smoke, capsys):
    out, _ = smoke
    run(compose_config(["experiment=smoke", f"output_dir={out}", "seed=1"]))
    assert capsys.readouterr().out.count("resumed from") == 1  # only the 3-4-5 baseline
    assert Path(out / "runs" / "M0_5_smoke.json").exists()
    assert np.load(out / "runs" / "M0_5_smoke.npz")["z"].shape == (3 * (2 * 5 - 5),)
