"""The persistent compilation cache: where it lives, that it is reused, and the switches that turn it off."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import jaxpallet as jp
from jaxpallet._cache import default_cache_dir

PROBE = """
import jax, jax.numpy as jnp, jaxpallet as jp
from jaxpallet.cli import run
listened = []
jax.monitoring.register_event_listener(lambda event, **kw: listened.append(event))
if {config!r} is not None:
    from omegaconf import OmegaConf
    cfg = OmegaConf.create({{"compilation_cache": {config}, "job": "missing"}})
    try:
        run(cfg)
    except Exception:
        pass
print("DIR", jp.compilation_cache_dir())
f = jax.jit(lambda x: jnp.sin(x) * {tag})
f(jnp.arange(3.0)).block_until_ready()
print("HITS", listened.count("/jax/compilation_cache/cache_hits"))
"""


def _probe(env_cache, tag, config=None):
    env = dict(os.environ, JAXPALLET_CACHE=str(env_cache))
    proc = subprocess.run(
        [sys.executable, "-c", PROBE.format(tag=tag, config=config)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = dict(line.split(" ", 1) for line in proc.stdout.splitlines() if line[:4] in ("DIR ", "HITS"))
    return lines["DIR"], int(lines["HITS"])


def test_second_process_loads_what_the_first_compiled(tmp_path):
    folder, hits = _probe(tmp_path / "xla", tag=1.25)
    assert folder == str(tmp_path / "xla") and hits == 0
    assert any((tmp_path / "xla").iterdir()), "nothing was written to the cache folder"
    folder, hits = _probe(tmp_path / "xla", tag=1.25)
    assert hits >= 1, "the second process recompiled instead of loading from the cache"


def test_off_switches(tmp_path):
    folder, _ = _probe("off", tag=2.5)
    assert folder == "None"
    folder, _ = _probe(tmp_path / "xla", tag=2.5, config=False)  # the root config's compilation_cache: false
    assert folder == "None"
    assert not list((tmp_path / "xla").glob("jit__lambda*")), "compiled after the switch, yet cached"


def test_default_folder(monkeypatch, tmp_path):
    monkeypatch.delenv("JAXPALLET_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "jaxpallet" / "xla"
    monkeypatch.setenv("JAXPALLET_CACHE", "~/elsewhere")
    assert default_cache_dir() == jp._cache.Path("~/elsewhere").expanduser()
    monkeypatch.setenv("JAXPALLET_CACHE", "OFF")
    assert default_cache_dir() is None


def test_bad_switch_is_named():
    from omegaconf import OmegaConf

    from jaxpallet.cli import run

    with pytest.raises(jp.ConfigError, match="compilation_cache"):
        run(OmegaConf.create({"compilation_cache": "maybe", "job": "optimize"}))
