"""Fuzzing every reader: the harness of benchmarks/bench_fuzz.py, and short campaigns.

The fast tier runs a few inputs per format; the slow tier (CI) about a minute in all. The long
campaign is the benchmark. Any crash, hang, memory blow-up or contract break fails the test and
names the seed file and the mutation, so it can be made a regression test.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def _bench() -> ModuleType:
    name = "bench_fuzz"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


fuzz = _bench()


def test_crc32c_check_value() -> None:
    assert fuzz.crc32c(b"123456789") == 0xE3069283  # the standard CRC-32C check value


def test_mutations_are_seeded_and_vary() -> None:
    data = bytes(range(256)) * 8
    a = [fuzz.mutate(data, "las", np.random.default_rng([5, i])) for i in range(40)]
    b = [fuzz.mutate(data, "las", np.random.default_rng([5, i])) for i in range(40)]
    assert a == b
    kinds = {desc.split()[0] for _, desc in a}
    assert {"flip", "truncate", "header"} <= kinds
    assert sum(out != data for out, _ in a) >= 35  # a mutation changes the bytes


def test_e57_checksums_fixed_after_a_change(tmp_path: Path) -> None:
    from scaffscan.io import write_cloud

    from .conftest import site_cloud

    p = tmp_path / "s.e57"
    write_cloud(site_cloud(30), p)
    buf = bytearray(p.read_bytes())
    buf[1100] ^= 0xFF
    fuzz.fix_e57_pages(buf, [1100])
    page = bytes(buf[1024:2048])
    assert int.from_bytes(page[1020:], "big") == fuzz.crc32c(page[:1020])


def _toy_reader(path: Path) -> Any:
    kind = path.read_bytes()
    if kind == b"crash":
        os.abort()
    if kind == b"hang":
        time.sleep(60)
    if kind == b"raw":
        raise KeyError("a library's error escaped")
    raise InvalidInputError(f"{path}: refused")


def test_runner_tells_crash_hang_and_contract(tmp_path: Path) -> None:
    outcomes = []
    with fuzz.runner(tmp_path, timeout_s=1.0, reader=_toy_reader) as run:
        for kind in (b"crash", b"refuse", b"hang", b"raw", b"refuse"):
            p = tmp_path / "input.bin"
            p.write_bytes(kind)
            outcomes.append(run.read(p)[0])
    assert outcomes == ["crash", "refused", "hang", "contract", "refused"]


def _campaign(corpus: Path, counts: dict[str, int], seed: int) -> list[str]:
    bad = []
    for group, n in counts.items():
        res = fuzz.campaign(n, seed=seed, corpus=corpus, save=None, groups=[group])[group]
        assert res.n == n
        bad += [f"{group}: {f['seed']}, {f['mutation']}: {f['outcome']} {f['detail']}"
                for f in res.findings]  # fmt: skip
    return bad


def test_fuzz_every_reader_briefly(corpus: Path) -> None:
    counts = {"las": 8, "ply": 20, "pcd": 20, "e57": 20, "text": 20}
    assert _campaign(corpus, counts, seed=1) == []


@pytest.mark.slow
def test_fuzz_every_reader_a_minute(corpus: Path) -> None:
    """CI's run: about a minute on two cores (LAZ inputs that make lazrs panic are retried
    with LASzip in a child process, which costs a Python start each)."""
    counts = {"las": 200, "ply": 1000, "pcd": 1000, "e57": 800, "text": 1000}
    assert _campaign(corpus, counts, seed=2) == []
