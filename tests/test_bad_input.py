"""Bad input a new user meets: one line on stderr, exit status 2, and no misleading result."""

import pytest

import jaxpallet as jp
from jaxpallet.cli import compose_config, run
from jaxpallet.fit import identify
from jaxpallet.io.measured import read_columns

BINARY = bytes(range(256)) * 4


def test_binary_csv_is_a_one_line_error(tmp_path):
    path = tmp_path / "not_text.csv"
    path.write_bytes(BINARY)
    with pytest.raises(jp.DataFileError, match=rf"^{path}: not a text \(UTF-8\) CSV file: byte 128 is b'\\x80'$"):
        read_columns(path, ("time_s",))
    with pytest.raises(jp.DataFileError, match="not a text"):
        identify.read_measurement(path)


@pytest.mark.parametrize("experiment", ["identify", "validate"])
def test_binary_csv_on_the_command_line(tmp_path, experiment, cli):
    path = tmp_path / "not_text.csv"
    path.write_bytes(BINARY)
    status, lines = cli(f"experiment={experiment}", f"{experiment}.data={path}", f"output_dir={tmp_path / 'out'}")
    assert (status, lines) == (2, [f"error: {path}: not a text (UTF-8) CSV file: byte 128 is b'\\x80'"])


def test_seed_that_is_not_a_number(tmp_path, cli):
    assert cli("seed=abc", "trajectory=poly345", f"output_dir={tmp_path}") == (2, ["error: seed = 'abc' must be a whole number >= 0"])
    with pytest.raises(jp.ConfigError, match=r"^seed = -1 must be a whole number >= 0$"):
        run(compose_config(["seed=-1", f"output_dir={tmp_path}"]))


FAST_GRADIENT = ["trajectory.M=5", "trajectory.samples=200", "search=gradient", "search.refine.iterations=20", "figures=false"]


def test_paper_rows_only_for_the_paper_task(tmp_path, capsys):
    run(compose_config(["trajectory=poly345", f"output_dir={tmp_path / 'paper'}", "figures=false"]))
    assert "Paper, Table 16" in capsys.readouterr().out
    run(compose_config(["trajectory=poly345", "task.duration=3.0", f"output_dir={tmp_path / 'other'}", "figures=false"]))
    out = capsys.readouterr().out
    assert "Paper, Table 16" not in out and "| 3-4-5 |" in out
    assert "Paper, Table 16" not in (tmp_path / "other" / "table16.md").read_text()


@pytest.mark.slow  # a whole job or a compile-heavy run of its own: make test-slow
def test_same_start_and_end_pose_warns_and_reports_no_worse_than_holding(tmp_path, capsys):
    results = run(compose_config(["task.end=[1.2,1.8,0.8,0.0]", *FAST_GRADIENT, f"output_dir={tmp_path}"]))
    err = capsys.readouterr().err
    assert "warning: task.start = task.end = (1.2, 1.8, 0.8, 0): the move has no displacement" in err
    runs = {r.name: r.total for r in results}
    holding = runs["3-4-5"]  # holding the arm up for 3.5 s costs copper loss only
    assert 1.0 < holding < 3.0
    # The Fourier start holds still to rounding; its still joints get no static friction,
    # so the search's answer is no worse than holding (it was 4.96 J when they did).
    assert runs["M0=5 gradient"] <= holding * (1 + 1e-9)


def test_an_order_beyond_the_memory_is_one_line_before_any_allocation(tmp_path, cli):
    status, [line] = cli("trajectory.M=1000000", f"output_dir={tmp_path}")
    assert status == 2
    assert line.startswith("error: trajectory.M = 1000000 needs about ") and "GiB of memory at its peak" in line
    largest = int(line.rsplit("M <= ", 1)[1])
    assert 1000 < largest < 1000000
    with pytest.raises(jp.ConfigError, match=r"^trajectory\.M = 1000000 needs about"):
        jp.optimize(jp.load_robot(), jp.load_task("paper"), M=1_000_000)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("+task.speed=2", r"^task\.speed is not a task setting \(known: duration, end, name, payload, start\)$"),
        ("trajectory.law=spline", r"^trajectory\.law = 'spline' must be one of poly345, poly4567 or fourier$"),
        ("+trajectory.order=4", r"^trajectory\.order is not a trajectory setting"),
        ("trajectory.synthesis=dct", r"^trajectory\.synthesis = 'dct' must be one of auto, matmul or fft$"),
    ],
)
def test_unknown_or_bad_settings_are_named(tmp_path, override, message):
    with pytest.raises(jp.ConfigError, match=message):
        run(compose_config([override, f"output_dir={tmp_path}"]))
