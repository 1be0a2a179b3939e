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


def _keep(data: bytes, group: str, rng: np.random.Generator) -> tuple[bytes, str]:
    return data, "keep"


def test_batch_runner_tells_crash_hang_and_contract(tmp_path: Path) -> None:
    """The worker reads a batch without a round trip per input; the parent, as watchdog,
    still classes each input and goes on after a crash or a hang with a fresh worker."""
    seeds = []
    for k, kind in enumerate((b"refuse", b"crash", b"refuse", b"hang", b"raw")):
        p = tmp_path / f"seed{k}.bin"
        p.write_bytes(kind)
        seeds.append(p)
    with fuzz.runner(tmp_path, timeout_s=1.0, reader=_toy_reader) as run:
        res = fuzz.fuzz_group("text", seeds, 6, seed=3, run=run, mutator=_keep)
        starts = run.starts
    assert res.n == 6
    assert dict(res.outcomes) == {"refused": 3, "crash": 1, "hang": 1, "contract": 1}
    assert [(f["input"], f["outcome"]) for f in res.findings] == [
        (1, "crash"),
        (3, "hang"),
        (4, "contract"),
    ]
    assert starts == 3  # the first worker, and one after each of the crash and the hang


def test_input_is_made_again_from_its_index() -> None:
    data = bytes(range(256)) * 8
    job = fuzz.Job("las", ("a.las",), (0,), 18, 0, 100)
    again = [fuzz.make_input(job, [data], i) for i in (41, 7, 41)]
    assert again[0] == again[2]
    assert again[0][0] != again[1][0] or again[0][1] != again[1][1]


def test_seeds_cover_every_point_format(tmp_path: Path) -> None:
    seeds = fuzz.seed_files(None, tmp_path)
    names = {p.name for g in ("las", "laz") for p in seeds[g]}
    for pf in range(11):
        assert {f"pf{pf}.las", f"pf{pf}.laz"} <= names
    e57 = {p.stem for p in seeds["e57"]}
    assert {"xyz", "intensity", "colour", "posed", "two_scans"} <= e57
    assert max(p.stat().st_size for g in seeds.values() for p in g) < 16_000


def _campaign(corpus: Path, counts: dict[str, int], seed: int) -> list[str]:
    bad = []
    results = fuzz.campaign(counts, seed=seed, corpus=corpus, save=None, groups=list(counts))
    for group, n in counts.items():
        res = results[group]
        assert res.n == n
        bad += [f"{group}: {f['seed']}, {f['mutation']}: {f['outcome']} {f['detail']}"
                for f in res.findings]  # fmt: skip
    return bad


def test_fuzz_every_reader_briefly(corpus: Path) -> None:
    counts = {"las": 8, "laz": 8, "ply": 20, "pcd": 20, "e57": 20, "text": 20}
    assert _campaign(corpus, counts, seed=1) == []


@pytest.mark.slow
def test_fuzz_every_reader_a_minute(corpus: Path) -> None:
    """CI's run: well under a minute on two cores (the few LAZ inputs that make lazrs panic
    are retried with LASzip in a child process, which costs a Python start each)."""
    counts = {"las": 500, "laz": 500, "ply": 1000, "pcd": 1000, "e57": 1000, "text": 1000}
    assert _campaign(corpus, counts, seed=2) == []


def _pf7_layer_garbage(tmp_path: Path) -> Path:
    """Found by benchmarks/bench_fuzz.py (input 24625 of laz): the seed of point format 7
    (LAS 1.4, POINT14 + RGB14 layered) with 16 bytes of a layer set to 0xFF; lazrs 0.8.2
    segfaults decoding it."""
    seeds = fuzz.seed_files(None, tmp_path / "seeds")
    (seed,) = [p for p in seeds["laz"] if p.name == "pf7.laz"]
    raw = bytearray(seed.read_bytes())
    raw[1099:1115] = b"\xff" * 16
    p = tmp_path / "crash.laz"
    p.write_bytes(bytes(raw))
    return p


def _read_in_a_child(code: str, path: Path) -> str:
    """Run ``code`` on ``path`` in a fresh interpreter (a segfault fails the test, not pytest);
    return what it printed."""
    import subprocess

    proc = subprocess.run(
        [sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, f"the read ended with exit code {proc.returncode}"
    assert proc.stderr == ""
    return proc.stdout.strip()


def test_fuzz_layered_chunk_garbage_does_not_crash(tmp_path: Path) -> None:
    """lazrs's segfault kills its forked child, not the reader: the lazrs backend fails with
    one line and the registry falls back to LASzip (in its own child), which reads the 40
    points (the damaged layer gives some fields garbage values, as LASzip decodes them)."""
    p = _pf7_layer_garbage(tmp_path)
    lazrs_only = (
        "import sys\nfrom pathlib import Path\nfrom scaffscan.io import _las\n"
        "from scaffscan.io._common import LibraryFailure\np = Path(sys.argv[1])\n"
        "try:\n    _las.read_las(p, sys.argv[1], p.stat().st_size)\n"
        "except LibraryFailure as exc:\n    print(exc.fallback, exc)\n"
    )
    said = _read_in_a_child(lazrs_only, p)
    crashed = "lazrs crashed decoding the points (SIGSEGV); the file is damaged, export it again"
    assert said == f"True {p}: {crashed}"
    registry = (
        "import sys\nimport numpy as np\nfrom scaffscan.io import read_cloud\n"
        "c = read_cloud(sys.argv[1])\nprint(len(c), bool(np.isfinite(c.xyz).all()))\n"
    )
    assert _read_in_a_child(registry, p) == "40 True"
