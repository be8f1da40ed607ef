"""The package as users install it: a wheel, in a fresh virtualenv, run from any folder."""

import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A wheel built from this checkout, installed into a new virtualenv. Its dependencies
    (JAX and the rest, hundreds of MB) are not downloaded again: a .pth line lends the
    test's own site-packages, which hold no importable jaxpallet (that is an editable
    finder, which a .pth path does not run)."""
    tmp = tmp_path_factory.mktemp("wheel")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp / "dist"), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stderr[-3000:]
    [wheel] = (tmp / "dist").glob("jaxpallet-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = Path(
        subprocess.run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], capture_output=True, text=True
        ).stdout.strip()
    )
    (site / "_lent_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert install.returncode == 0, install.stderr[-3000:]
    return venv, tmp


@pytest.mark.slow  # an end-to-end run (a process of its own, or a whole job): make test-slow
def test_wheel_ships_the_config_tree_and_runs_from_any_folder(installed):
    venv, tmp = installed
    elsewhere = tmp / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "JAXPALLET_CONFIGS"}
    in_venv = lambda *args: subprocess.run(args, capture_output=True, text=True, cwd=elsewhere, env=env, timeout=300)
    probe = in_venv(
        venv / "bin" / "python",
        "-c",
        "import jaxpallet, json; r = jaxpallet.load_robot(); print(json.dumps([jaxpallet.__file__, r.name]))",
    )
    assert probe.returncode == 0, probe.stderr[-3000:]
    where, name = json.loads(probe.stdout.strip().splitlines()[-1])
    assert name == "md1200yj" and str(venv) in where and str(ROOT) not in where  # the installed copy, not this checkout
    run = in_venv(venv / "bin" / "jaxpallet", "trajectory=poly345", "figures=false", f"output_dir={elsewhere / 'out'}")
    assert run.returncode == 0, run.stderr[-3000:]
    results = json.loads((elsewhere / "out" / "results.json").read_text())
    assert results["trajectories"][0]["energy"]["sum"]["total"] == pytest.approx(1095.42, abs=0.01)
