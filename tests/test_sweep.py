"""The sweep over M: monotone with warm starts, resumable, gathered into Figure 18."""

import dataclasses
import itertools
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.io.stores import SweepStore
from jaxpallet.search.problem import boundary_error
from jaxpallet.studies.sweep import RESULTS_FILE

# A fast sweep: gradient refinement only, few iterations, two buckets, a small report grid,
# no limits enforced (each order is still checked against them).
FAST = [
    "experiment=sweep_m",
    "search=gradient",
    "sweep=best",
    "limits=none",
    "sweep.buckets=[8,16]",
    "sweep.report_samples=1000",
    "sweep.evolution_max_order=null",
    "search.refine.iterations=15",
    "search.refine.sign_widths=[1.0]",
    "search.refine.abs_widths=[1.0]",
    "sweep.warm_refine.iterations=10",
]


def _records(path):
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.fixture(scope="module")
def short_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    one_bucket = [a for a in FAST if not a.startswith("sweep.buckets")] + ["sweep.buckets=[8]"]  # one compiled bucket
    summary = run(compose_config([*one_bucket, "sweep.stop=8", f"output_dir={out}"]))
    return out, summary


def test_warm_started_energy_is_non_increasing(short_sweep):
    out, summary = short_sweep
    recs = _records(out / RESULTS_FILE)
    assert [r["M"] for r in recs] == list(range(3, 9))
    E = np.array([r["energy"]["sum"]["total"] for r in recs])
    assert np.all(E[1:] <= E[:-1] * (1 + 1e-6))
    assert E[-1] < E[0] - 200.0  # 1248 J at M = 3 down to under 1050 J by M = 8
    assert summary["non_increasing"] and summary["min_at"] == 8
    for prev, rec in itertools.pairwise(recs):
        assert rec["warm_start"] and rec["started_from"] == prev["M"]
        assert rec["boundary_error"] < 1e-9 and rec["quadrature_change_at_2N"] < 1e-4
        assert rec["limits"]["grid"] == 8 * 1000 + 2 and rec["feasible"] == rec["limits"]["feasible"]
        if rec["chosen"] == "warm_start":  # the embedded optimum of M - 1: exactly its energy
            assert rec["energy"]["sum"]["total"] == pytest.approx(prev["energy"]["sum"]["total"], rel=1e-12)
    typed = SweepStore(out / RESULTS_FILE).load()  # the same lines, read back as typed records
    assert [r.total for r in typed.values()] == E.tolist() and typed[8].z.shape == (3, 2 * 8 - 5)
    assert (out / "figure18.png").stat().st_size > 10_000
    assert (out / "sweep_table.csv").read_text().count("\n") == 1 + len(recs)


def test_store_drops_a_torn_line_and_checks_the_fingerprint(tmp_path, short_sweep):
    records = SweepStore(short_sweep[0] / RESULTS_FILE).load()
    store = SweepStore(tmp_path / "s.jsonl", fingerprint="abc")
    for M in (3, 4, 5):
        store.append(dataclasses.replace(records[M], fingerprint="abc"))
    with open(store.path, "ab") as fh:
        fh.write(b'{"M": 6, "fingerp')  # a kill in the middle of a write
    assert sorted(store.load()) == [3, 4, 5] and store.load()[4].total == records[4].total
    assert store.path.read_bytes().endswith(b"}\n")  # the torn tail is cut
    with pytest.raises(jp.ConfigError, match="holds a sweep of another configuration"):
        SweepStore(store.path, fingerprint="xyz").load()
    lines = store.path.read_text().splitlines()
    store.path.write_text(f"{lines[0]}\nnot json\n{lines[2]}\n")
    with pytest.raises(jp.DataFileError, match=r"s\.jsonl: line 2 is not a JSON record"):
        store.load()


def test_a_stored_result_is_fingerprinted_with_jax_s_version_a_problem_key_is_not(monkeypatch, robot, task):
    """One fingerprint policy: a stored result (a run, a sweep order) is reused only under
    the same JAX; a problem's identity (the best-known table's key) outlives versions; a
    sweep file of the unversioned fingerprint (written before this policy) resumes under it."""
    import jax

    from jaxpallet.io.stores import fingerprint, result_fingerprint
    from jaxpallet.plan.best_known import problem_key
    from jaxpallet.studies.sweep import SweepSpec, sweep_store

    search, sweep = jp.search_spec("gradient"), SweepSpec()
    before = (result_fingerprint({"a": 1}, ()), fingerprint({"a": 1}, ()), problem_key(robot, task, 8, 1000, jp.limits_spec(None)))
    store = sweep_store("s.jsonl", robot, task, search, sweep, 0, jp.limits_spec(None), jp.EnergySpec())
    monkeypatch.setattr(jax, "__version__", "0.0.1")
    after = (result_fingerprint({"a": 1}, ()), fingerprint({"a": 1}, ()), problem_key(robot, task, 8, 1000, jp.limits_spec(None)))
    other = sweep_store("s.jsonl", robot, task, search, sweep, 0, jp.limits_spec(None), jp.EnergySpec())
    assert before[0] != after[0] and before[1:] == after[1:]
    assert store.fingerprint != other.fingerprint and store.legacy == other.legacy != store.fingerprint


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_killed_sweep_resumes_with_every_order_once(tmp_path):
    out = tmp_path / "killed"
    args = [sys.executable, "-m", "jaxpallet", *FAST, "sweep.stop=10", f"output_dir={out}"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    path = out / RESULTS_FILE
    deadline = time.time() + 240
    try:
        while time.time() < deadline and (not path.exists() or path.read_text().count("\n") < 2):
            time.sleep(0.2)
        assert proc.poll() is None, "the sweep finished before it could be killed"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done_before = path.read_text().count("\n")
    assert 2 <= done_before < 8
    with open(path, "ab") as fh:
        fh.write(b'{"M": 99, "energy": {"sum"')  # as if killed mid-write
    run(compose_config([*FAST, "sweep.stop=10", f"output_dir={out}"]))
    lines = path.read_text().splitlines()
    recs = [json.loads(line) for line in lines]  # every line is a whole record
    assert sorted(r["M"] for r in recs) == list(range(3, 11))  # each order exactly once
    assert len({r["fingerprint"] for r in recs}) == 1
    E = [r["energy"]["sum"]["total"] for r in sorted(recs, key=lambda r: r["M"])]
    assert all(b <= a * (1 + 1e-6) for a, b in itertools.pairwise(E))


@pytest.mark.slow  # a minute or more with an empty compilation cache: make test-slow
def test_multirun_points_and_report(tmp_path, short_sweep):
    sweep_dir = tmp_path / "multirun"
    args = [
        sys.executable,
        "-m",
        "jaxpallet",
        "-m",
        "experiment=sweep_point",
        "trajectory.M=3,5",
        "search=gradient",
        "limits=none",
        "search.refine.iterations=15",
        "sweep.report_samples=1000",
        f"hydra.sweep.dir={sweep_dir}",
    ]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    files = sorted(sweep_dir.rglob(RESULTS_FILE))
    assert [f.parent.name for f in files] == ["M3", "M5"]
    assert all(not r["warm_start"] for f in files for r in _records(f))
    out = tmp_path / "report"
    report = subprocess.run(
        [
            sys.executable,
            "-m",
            "jaxpallet",
            "experiment=sweep_report",
            f"sweep_report.paths=['{sweep_dir}','{short_sweep[0]}']",
            f"sweep_report.out={out}",
            f"hydra.run.dir={tmp_path / 'hydra'}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert report.returncode == 0, report.stderr[-2000:]
    assert "gradient (cold starts): total J" in report.stdout and "gradient (warm starts): total J" in report.stdout
    assert (out / "figure18.png").exists() and "M,total_J" in (out / "sweep_table.csv").read_text()


def test_report_of_nothing_is_a_clean_error(tmp_path, cli):
    assert cli("experiment=sweep_report", f"sweep_report.paths=['{tmp_path}']") == (2, [f"error: no sweep.jsonl under {tmp_path}"])


def _multirun(launcher_args: list[str], sweep_dir) -> dict[int, dict]:
    args = [
        sys.executable, "-m", "jaxpallet", "-m", *launcher_args, "trajectory.M=3,4,5", "search=gradient", "limits=none",
        "search.refine.iterations=15", "sweep.report_samples=1000", f"hydra.sweep.dir={sweep_dir}",
    ]  # fmt: skip
    proc = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return {r["M"]: r for f in sorted(sweep_dir.rglob(RESULTS_FILE)) for r in _records(f)}


@pytest.mark.slow
def test_submitit_local_jobs_write_the_joblib_records(tmp_path):
    """The SLURM experiment's launcher config, run for real by submitit's local executor
    (real submitit jobs, as local processes), gives the records the joblib multirun gives."""
    submitit = _multirun(["experiment=sweep_slurm", "hydra/launcher=submitit_local"], tmp_path / "submitit")
    joblib = _multirun(["experiment=sweep_point"], tmp_path / "joblib")
    assert sorted(submitit) == sorted(joblib) == [3, 4, 5]
    assert list((tmp_path / "submitit").rglob("*_submitted.pkl")), "no submitit job files: not run by submitit"
    for M in (3, 4, 5):
        a, b = submitit[M], joblib[M]
        assert a["energy"] == b["energy"] and a["z"] == b["z"] and a["feasible"] == b["feasible"]
        assert not a["warm_start"] and a["search"] == b["search"] == "gradient"


def test_cold_restart_keeps_the_better_of_the_warm_and_the_cold_search(tmp_path):
    base = [*FAST, "sweep.stop=5", "sweep.evolution_max_order=5"]
    run(compose_config([*base, f"output_dir={tmp_path / 'warm'}"]))
    run(compose_config([*base, "sweep.cold_restart=true", f"output_dir={tmp_path / 'both'}"]))
    w = {r["M"]: r for r in _records(tmp_path / "warm" / RESULTS_FILE)}
    b = {r["M"]: r for r in _records(tmp_path / "both" / RESULTS_FILE)}
    assert [b[M]["restarts"] for M in (3, 4, 5)] == [1, 2, 2]  # M = 3 has no warm start
    # M = 4 starts from the same M = 3 optimum in both: the cold search can only add
    assert b[3]["energy"] == w[3]["energy"]
    assert b[4]["energy"]["sum"]["total"] <= w[4]["energy"]["sum"]["total"] * (1 + 1e-9)


def test_cold_strategy_adds_seeded_evolutionary_searches_and_can_only_lower_the_energy(tmp_path):
    base = [*FAST, "sweep.stop=4", "sweep.evolution_max_order=4", "sweep.cold_restart=true"]
    run(compose_config([*base, f"output_dir={tmp_path / 'gradient'}"]))
    run(compose_config([*base, "sweep.cold_strategy=auto_cma", "sweep.evolution_restarts=2", f"output_dir={tmp_path / 'cma'}"]))
    g = {r["M"]: r for r in _records(tmp_path / "gradient" / RESULTS_FILE)}
    c = {r["M"]: r for r in _records(tmp_path / "cma" / RESULTS_FILE)}
    # M = 3: its own search and 2 CMA-ES seeds; M = 4: warm, cold gradient and 2 seeds
    assert [c[M]["restarts"] for M in (3, 4)] == [3, 4] and [g[M]["restarts"] for M in (3, 4)] == [1, 2]
    assert c[3]["energy"]["sum"]["total"] <= g[3]["energy"]["sum"]["total"] * (1 + 1e-9)
    assert all(c[M]["strategy"] in ("optax lbfgs", "CMA_ES + optax lbfgs") for M in (3, 4))


def test_an_answer_truncated_down_is_exact_where_the_higher_answer_came_from_below(robot, task):
    """The pass down's truncation (the sweep's ``_warm_start`` from a higher order: the fit
    of :func:`jaxpallet.motion.fourier.truncate`): an order-8 motion carried up to order 10
    comes back as itself, and any order-10 motion truncated to 8 meets the rest-to-rest
    constraints."""
    from jaxpallet.search.problem import boundary_error
    from jaxpallet.studies.sweep import _warm_start

    none = jp.limits_spec("none")
    p8, p10 = jp.make_problem(robot, task, 8, bucket=16), jp.make_problem(robot, task, 10, bucket=16)
    free = lambda p: np.asarray(p.family.free_mask).astype(bool)
    z8 = np.random.default_rng(3).normal(scale=0.05, size=(3, int(free(p8).sum())))
    up = np.asarray(_warm_start(p10, task, (8, z8), none)).reshape(3, -1)[:, free(p10)]
    back = np.asarray(_warm_start(p8, task, (10, up), none)).reshape(3, -1)[:, free(p8)]
    np.testing.assert_allclose(back, z8, atol=1e-9)
    z10 = np.random.default_rng(4).normal(scale=0.05, size=(3, int(free(p10).sum())))
    assert boundary_error(p8, _warm_start(p8, task, (10, z10), none)) < 1e-9


def test_the_pass_down_and_the_carry_up(tmp_path):
    """With ``sweep.descend``: an order's answer is replaced only by a better one, truncated
    from the order above and refined; every order says how it was reached; the curve is
    non-increasing by construction; a rerun of the finished sweep appends nothing."""
    one_bucket = [a for a in FAST if not a.startswith("sweep.buckets")] + ["sweep.buckets=[8]", "sweep.stop=8", "sweep.descend=true"]
    cfg = compose_config([*one_bucket, f"output_dir={tmp_path}"])
    run(cfg)
    path = tmp_path / RESULTS_FILE
    lines = _records(path)
    first, last = {}, {}
    for r in lines:
        first.setdefault(r["M"], r)
        last[r["M"]] = r  # the file's last record of an order is the order's
    kinds = ("searched", "refined from M = ", "carried from M = ", "truncated from M = ", "carried up from M = ")
    assert sorted(last) == list(range(3, 9)) and all(r["reached"].startswith(kinds) for r in last.values())
    truncated = [M for M, r in last.items() if r["reached"].startswith("truncated")]
    assert truncated, [r["reached"] for r in lines]
    for M in truncated:
        assert last[M]["started_from"] == M + 1 and last[M]["energy"]["sum"]["total"] < first[M]["energy"]["sum"]["total"]
    E = [last[M]["energy"]["sum"]["total"] for M in range(3, 9)]
    assert all(b <= a * (1 + 1e-12) for a, b in itertools.pairwise(E)), E
    before = path.read_text()
    run(cfg)
    assert path.read_text() == before


def test_thinned_orders_are_spaced_by_a_fraction_of_m_and_keep_the_anchors():
    from jaxpallet.studies.sweep import SweepSpec

    spec = SweepSpec(start=3, stop=600, thin_above=128, thin_spacing=0.025, anchors=(3, 200, 256, 400, 600))
    v = spec.visited()
    assert v[:126] == list(range(3, 129)) and {200, 256, 400, 600} <= set(v) and v[-1] == 600
    gaps = [(b - a) / a for a, b in itertools.pairwise(v) if a >= 128]
    assert all(0.0 < g <= 0.025 + 1.0 / 128 for g in gaps), gaps  # spaced by 2.5% of M, rounded up to a whole order
    assert 199 not in v and 255 not in v  # no order just below an anchor
    assert len(v) < 200 and SweepSpec(stop=600).visited() == list(range(3, 601))


def test_a_tightening_refines_at_the_narrow_end_of_the_schedule_that_found_the_answer():
    from jaxpallet.studies.sweep import TIGHTENING_STAGES, _tightening

    wide = jp.RefineSpec(sign_widths=(5.0, 1.0, 0.2, 0.05, 0.01), abs_widths=(5.0, 1.0, 0.2, 0.05, 0.01), iterations=400)
    search = jp.SearchSpec(name="anchor", strategy="none", refine=wide)
    narrow = _tightening(search).refine
    assert narrow.sign_widths == narrow.abs_widths == (0.05, 0.01) and narrow.stages == TIGHTENING_STAGES
    assert narrow.iterations == 400 and _tightening(search).name == "anchor"
    short = jp.SearchSpec(name="polish", strategy="none", refine=jp.RefineSpec(sign_widths=(0.02, 0.01), abs_widths=(0.02, 0.01)))
    assert _tightening(short) == short and _tightening(jp.SearchSpec(name="none", strategy="none")).refine is None


def test_a_thinned_sweep_carries_the_orders_it_does_not_visit(tmp_path):
    """``sweep.thin_above``: the orders between the visited ones take the answer of the
    visited order below, embedded exactly (the same energy), and say so; the visited ones
    are searched and walked down; a rerun appends nothing."""
    one_bucket = [a for a in FAST if not a.startswith("sweep.buckets")] + ["sweep.buckets=[8]", "sweep.stop=8", "sweep.descend=true"]
    cfg = compose_config([*one_bucket, "sweep.thin_above=4", "sweep.thin_spacing=0.3", f"output_dir={tmp_path}"])
    run(cfg)
    path = tmp_path / RESULTS_FILE
    last = {r["M"]: r for r in _records(path)}
    assert sorted(last) == list(range(3, 9))
    E = {M: r["energy"]["sum"]["total"] for M, r in last.items()}
    robot, task = jp.load_robot(), jp.load_task("paper")
    for M, below in ((5, 4), (7, 6)):  # visited: 3, 4, 6, 8
        assert last[M]["reached"] in (f"carried from M = {below}", f"carried up from M = {below}"), last[M]["reached"]
        assert E[M] == pytest.approx(E[below], rel=1e-12)
        # the record's decision vector is M's own, and its motion has the energy the record states
        problem = jp.make_problem(robot, task, M, samples=1000, limits=jp.limits_spec("none"))
        z = np.asarray(SweepStore(path).load(repair=False)[M].z).reshape(-1)
        assert z.size == 3 * (2 * M - 5) and boundary_error(problem, z) < 1e-9
        assert float(jp.total_energy(problem, z)) == pytest.approx(E[M], rel=1e-9)
    assert not any(last[M]["reached"].startswith("carried") for M in (3, 4, 6, 8) if last[M]["reached"] != "carried up from M = 7")
    assert all(E[b] <= E[a] * (1 + 1e-12) for a, b in itertools.pairwise(range(3, 9))), E
    before = path.read_text()
    run(cfg)
    assert path.read_text() == before


@pytest.mark.slow  # a whole sweep job (about 15 s warm): make test-slow
def test_a_high_anchor_also_refines_the_base_order_s_answer(tmp_path):
    """``sweep.anchor_base``: above ``anchor_max_order`` an anchor's refinement also runs from
    the base order's answer (embedded exactly), beside the order below's; other orders, and
    an anchor whose order below is the base, run one search."""
    from jaxpallet.studies.sweep import SweepSpec, _base

    spec = SweepSpec(anchors=(3, 4, 7, 8), anchor_max_order=3, anchor_base=4, stop=8)
    done = {M: type("R", (), {"z": np.full((3, 1), M)})() for M in range(3, 7)}
    assert _base(spec, done, 7)[0] == 4 and _base(spec, done, 6) is None  # 6: not an anchor
    assert _base(spec, {3: done[3], 4: done[4]}, 5) is None  # not an anchor, and 4 is the order below
    assert _base(dataclasses.replace(spec, anchor_base=None), done, 7) is None
    args = [
        "experiment=sweep_m", "search=gradient", "sweep=anchored", "limits=none", "sweep.buckets=[8]",
        "sweep.report_samples=1000", "sweep.evolution_max_order=null", "search.refine.iterations=15",
        "search.refine.sign_widths=[1.0]", "search.refine.abs_widths=[1.0]", "sweep.warm_refine.iterations=10",
        "sweep.anchors=[3,4,7]", "sweep.anchor_max_order=3", "sweep.anchor_base=4", "sweep.anchor_refine.iterations=15",
        "sweep.anchor_refine.sign_widths=[1.0,0.05]", "sweep.anchor_refine.abs_widths=[1.0,0.05]", "sweep.descend=false",
        "sweep.cold_restart=false", "sweep.cold_strategy=null", "sweep.anchor_polish=null", "sweep.stop=7", f"output_dir={tmp_path}",
    ]  # fmt: skip
    run(compose_config(args))
    r = {x["M"]: x for x in _records(tmp_path / RESULTS_FILE)}
    assert [r[M]["restarts"] for M in range(3, 8)] == [1, 1, 1, 1, 2]
    assert r[7]["reached"] in ("refined from M = 4", "refined from M = 6", "carried from M = 6"), r[7]["reached"]
    E = [r[M]["energy"]["sum"]["total"] for M in range(3, 8)]
    assert all(b <= a * (1 + 1e-12) for a, b in itertools.pairwise(E)), E


def test_a_deep_anchor_adds_the_deep_search_from_the_polynomial_path():
    """``sweep.deep_anchors``: at such an order the deep search also runs, from the 3-4-5
    path (the start a cold search has), beside the warm chain's; other orders do not run it."""
    from jaxpallet.studies.sweep import COLD, WARM, SweepSpec, _searches

    search, deep = jp.load_search("gradient"), jp.load_search("deep")
    spec = SweepSpec(anchors=(5,), deep_anchors=(5, 6), deep_search=deep, stop=8, buckets=(8,), report_samples=1000)
    plans = {M: _searches(search, spec, M, warm=True) for M in (4, 5, 6)}
    for M in spec.deep_anchors:
        assert plans[M][0].start == WARM and plans[M][-1] == (COLD, deep, 1)
    assert deep not in [p.how for p in plans[4]]
    assert deep.refine.stages == 12 and deep.refine.iterations == 6000  # the preset's schedule, as its config says
    # without a deep search nothing is added
    assert len(_searches(search, dataclasses.replace(spec, deep_search=None), 6, warm=True)) == len(plans[6]) - 1


def test_the_polish_visits_the_anchors_up_to_its_cap_once(monkeypatch):
    """``_polish``: every anchor up to ``polish_max_order`` that the sweep holds, in order,
    whatever reached it (carried up included), except one polished before (a resumed run);
    a polish that gains nothing (None) keeps the order's record."""
    from jaxpallet.studies.sweep import POLISHED, SweepSpec, _polish

    spec = SweepSpec(stop=70, anchors=(3, 5, 6, 8, 64, 80), polish_max_order=64)
    reached = {3: "searched", 5: f"searched{POLISHED}", 6: "carried up from M = 5", 8: "truncated from M = 9", 64: "searched"}
    record = lambda M, how: type("Record", (), {"M": M, "reached": how})()
    done = {M: record(M, how) for M, how in {**reached, 80: "searched"}.items()}
    asked, kept = [], []

    def polish(M, current):
        asked.append(M)
        return None if M == 8 else record(M, current.reached + POLISHED)

    def keep(r):
        kept.append(r.M)
        done[r.M] = r

    monkeypatch.setattr("jaxpallet.studies.sweep._line", lambda head, r, e345: "")
    _polish(spec, done, polish, keep, lambda _: None, 1.0)
    assert asked == [3, 6, 8, 64]  # 5 polished before, 80 above the cap
    assert kept == [3, 6, 64] and done[8].reached == "truncated from M = 9" and done[6].reached == "carried up from M = 5, polished"


@pytest.mark.slow  # three short sweeps (about 10 s warm, 19 s cold at -O0): make test-slow
def test_the_polish_lowers_the_anchors_last_and_only_lowers(tmp_path, robot, task):
    """``sweep.anchor_polish``: after the pass down, each anchor up to ``polish_max_order``
    is refined at narrower widths and its record replaced only where that is lower (its
    ``reached`` then ends in ", polished"); the chain and the pass down are those of the
    same sweep without the polish, record for record, so no order ends higher than there;
    the carry up runs after it; a resumed run does not polish again."""
    from jaxpallet.model.baseline import polynomial_baseline
    from jaxpallet.studies.sweep import POLISHED, SweepSpec, run_chain, sweep_store

    short = jp.RefineSpec(sign_widths=(1.0, 0.05, 0.01), abs_widths=(1.0, 0.05, 0.01), iterations=30, memory=20)
    narrow = jp.RefineSpec(sign_widths=(0.01, 0.003, 0.001), abs_widths=(0.01, 0.003, 0.001), iterations=60, memory=20)
    search = dataclasses.replace(jp.load_search("gradient"), refine=short)
    spec = SweepSpec(
        stop=7, buckets=(8,), report_samples=1000, anchors=(4, 6, 7), anchor_refine=short,
        warm_refine=dataclasses.replace(short, iterations=10), descend=True, descend_refine=short, polish_max_order=6,
    )  # fmt: skip
    limits, e345 = jp.limits_spec("none"), polynomial_baseline(robot, task, 1000).total
    out = {}
    for name, sweep in (("plain", spec), ("polished", dataclasses.replace(spec, anchor_polish=narrow))):
        store = sweep_store(tmp_path / f"{name}.jsonl", robot, task, search, sweep, 0, limits, jp.EnergySpec())
        out[name] = {
            r.M: r for r in run_chain(robot, task, search, sweep, 0, store, e345, say=lambda _: None, limits=limits, look_ahead=False)
        }
    lines = {name: [(r["M"], r["reached"], r["energy"]["sum"]["total"]) for r in _records(tmp_path / f"{name}.jsonl")] for name in out}
    polished = [line for line in lines["polished"] if line[1].endswith(POLISHED)]
    assert polished and {M for M, _, _ in polished} <= {4, 6}  # anchors up to polish_max_order only
    before_polish = [line for line in lines["polished"] if not line[1].endswith(POLISHED) and not line[1].startswith("carried up")]
    assert before_polish == [line for line in lines["plain"] if not line[1].startswith("carried up")]  # the same chain and pass down
    for M in range(3, 8):
        assert out["polished"][M].total <= out["plain"][M].total * (1 + 1e-12), M
    assert any(out["polished"][M].total < out["plain"][M].total for M, _, _ in polished)
    E = [out["polished"][M].total for M in range(3, 8)]
    assert all(b <= a * (1 + 1e-12) for a, b in itertools.pairwise(E)), E  # the carry up after it
    # resumed: nothing left to do, nothing polished again
    n = len(lines["polished"])
    sweep = dataclasses.replace(spec, anchor_polish=narrow)
    store = sweep_store(tmp_path / "polished.jsonl", robot, task, search, sweep, 0, limits, jp.EnergySpec())
    run_chain(robot, task, search, sweep, 0, store, e345, say=lambda _: None, limits=limits, look_ahead=False)
    assert not [r for r in _records(tmp_path / "polished.jsonl")[n:] if r["reached"].endswith(POLISHED)]


@pytest.mark.slow  # two short sweeps with CMA-ES (about 15 s warm, a minute cold): make test-slow
def test_the_searches_run_ahead_of_the_chain_give_the_same_sweep(tmp_path, robot, task):
    """``run_chain(look_ahead=True)``: the orders' searches from the polynomial path (an
    anchor's ``anchor_search``, ``cold_restart``, ``cold_strategy``) run in a side lane
    ahead of the chain; every order's answer, energy and how it was reached, and the order
    of the records in the file (the pass down's among them), are exactly those of the sweep
    that runs them one after another."""
    from jaxpallet.model.baseline import polynomial_baseline
    from jaxpallet.studies.sweep import COLD, SweepSpec, _searches, run_chain, sweep_store

    short = jp.RefineSpec(sign_widths=(1.0, 0.1), abs_widths=(1.0, 0.1), iterations=20, memory=20)
    search = dataclasses.replace(jp.load_search("gradient"), refine=short)
    spec = SweepSpec(
        stop=6, buckets=(8,), report_samples=1000, anchors=(4, 6), anchor_search=search, anchor_refine=short,
        warm_refine=dataclasses.replace(short, iterations=10), evolution_max_order=4, cold_restart=True, cold_strategy="auto_cma",
        descend=True, descend_refine=short,
    )  # fmt: skip
    assert [p.start for p in _searches(search, spec, 4, warm=True)].count(COLD) == 3  # anchor_search, cold_restart, CMA-ES
    limits = jp.limits_spec("none")
    e345 = polynomial_baseline(robot, task, 1000).total
    records = {}
    for ahead in (False, True):
        store = sweep_store(tmp_path / f"ahead_{ahead}.jsonl", robot, task, search, spec, 0, limits, jp.EnergySpec())
        records[ahead] = run_chain(robot, task, search, spec, 0, store, e345, say=lambda _: None, limits=limits, look_ahead=ahead)
    for a, b in zip(records[False], records[True], strict=True):
        assert (a.M, a.reached, a.restarts, a.chosen) == (b.M, b.reached, b.restarts, b.chosen)
        assert a.total == b.total and np.array_equal(np.asarray(a.z), np.asarray(b.z))
    lines = {ahead: [(r["M"], r["reached"]) for r in _records(tmp_path / f"ahead_{ahead}.jsonl")] for ahead in (False, True)}
    assert lines[True] == lines[False]
    assert "searched" in {r.reached for r in records[True]} and any(reached.startswith("truncated") for _, reached in lines[True])


def test_an_evolution_anchor_adds_the_long_cma_search_from_the_polynomial_path():
    """``sweep.evolution_anchors``: at such an order ``evolution_search`` (the sweep's
    ``cma_long`` preset: CMA-ES, then its continuation, on the order's own grid) also runs
    from the 3-4-5 path, once per CMA-ES seed; other orders do not run it."""
    from jaxpallet.jobs.sweep import _specs
    from jaxpallet.studies.sweep import COLD, _searches

    _, search, sweep, *_ = _specs(compose_config(["experiment=sweep_m"]))
    assert sweep.evolution_anchors == (10,) and sweep.evolution_search.name == "cma_long"
    extra = sweep.evolution_search
    assert extra.evolutionary and extra.population_size == 100 and extra.refine.stages == 10
    assert extra.min_samples is None  # the order's own grid (1000 samples at M = 10), not the presets' 300
    plans = _searches(search, sweep, 10, warm=True)
    assert (
        COLD,
        extra,
        sweep.evolution_anchor_restarts,
    ) in plans and sweep.evolution_anchor_restarts == 1  # seeds 0 and 1 both reach its basin
    assert all(extra not in [p.how for p in _searches(search, sweep, M, warm=True)] for M in (9, 11, 20))
    assert all(p.seeds == 1 for p in plans if not p.how.evolutionary)
    # another evolutionary search (the cold strategy up to evolution_max_order) runs the sweep's seeds
    cold = [p for p in _searches(search, sweep, 4, warm=True) if p.how.evolutionary]
    assert cold and all(p.seeds == sweep.evolution_restarts == 3 for p in cold)
