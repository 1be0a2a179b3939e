"""Writers: what scaffscan writes reads back the same, and a write cut off half way leaves no
file under the target's name (nor a temporary one), for every format and ``report.json``.

The cut is real: a child process runs each writer with the file-size limit (``RLIMIT_FSIZE``)
set below the size of the file, so the operating system refuses the write in the middle, inside
laspy, lazrs, libE57 or numpy, as a full disk would.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from scaffscan.cloud import PointCloud
from scaffscan.io import SUPPORTED_FORMATS, read_cloud, read_report, write_cloud, write_report
from scaffscan.model import Component, InputInfo, Report, ScaffoldModel, Tube

from .conftest import site_cloud

# the precision each format stores xyz with: LAS 0.1 mm integers, E57 float32 about a 1 m
# floor (0.1 mm at 1000 m), text 6 decimals; the binary PLY / PCD keep float64 exactly
XYZ_ATOL = {"las": 5e-5, "laz": 5e-5, "e57": 1e-4, "xyz": 5e-7, "pts": 5e-7, "csv": 5e-7,
            "txt": 5e-7, "ply": 0.0, "pcd": 0.0}  # fmt: skip
KEPT = {"e57": ("intensity", "rgb", "station"), "pts": ("intensity", "rgb")}


@pytest.mark.parametrize("fmt", SUPPORTED_FORMATS)
def test_written_twice_reads_the_same(tmp_path: Path, fmt: str) -> None:
    """Write, read, write again, read again: the second copy equals the first read exactly
    (a writer loses nothing it kept the first time), and both are within the format's
    precision of the cloud written."""
    cloud = site_cloud(300, seed=21)
    a, b = tmp_path / f"a.{fmt}", tmp_path / f"b.{fmt}"
    write_cloud(cloud, a)
    first = read_cloud(a)
    write_cloud(first, b)
    second = read_cloud(b)
    np.testing.assert_allclose(first.xyz, cloud.xyz, rtol=0, atol=XYZ_ATOL[fmt])
    np.testing.assert_allclose(second.xyz, first.xyz, rtol=0, atol=XYZ_ATOL[fmt])
    assert set(second.field_names) == set(first.field_names)
    for name in KEPT.get(fmt, cloud.field_names):
        tol = 1e-6 if name == "normal" else 0
        np.testing.assert_allclose(first[name], cloud[name], atol=tol, err_msg=name)
        np.testing.assert_allclose(second[name], first[name], atol=tol, err_msg=name)


def test_report_written_twice_reads_the_same(tmp_path: Path) -> None:
    model = ScaffoldModel(
        [Component("U1", "upright", Tube([835000.5, 817000.25, 0], [835000.5, 817000.25, 2]))]
    )
    report = Report(model=model, input=InputInfo("scan.las", "las", 1000))
    write_report(report, tmp_path / "a.json")
    first = read_report(tmp_path / "a.json")
    write_report(first, tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


_CHILD = textwrap.dedent(
    """
    import json, resource, signal, sys
    from pathlib import Path
    import numpy as np
    from scaffscan.cloud import PointCloud
    from scaffscan.errors import InvalidInputError
    from scaffscan.io import write_cloud, write_report
    from scaffscan.model import Component, InputInfo, Report, ScaffoldModel, Tube

    folder, formats = Path(sys.argv[1]), sys.argv[2].split(",")
    rng = np.random.default_rng(3)
    n = 20000
    cloud = PointCloud(rng.uniform(0, 50, (n, 3)), {"intensity": rng.integers(0, 4096, n),
                                                    "rgb": rng.integers(0, 256, (n, 3))})
    comps = [Component(f"U{i}", "upright", Tube([i, 0, 0], [i, 0, 2])) for i in range(400)]
    report = Report(model=ScaffoldModel(comps), input=InputInfo("s.las", "las", n))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG
    resource.setrlimit(resource.RLIMIT_FSIZE, (16384, resource.RLIM_INFINITY))
    out = {}
    for fmt in formats:
        sub = folder / fmt
        sub.mkdir()
        target = sub / ("report.json" if fmt == "report" else f"scan.{fmt}")
        try:
            if fmt == "report":
                write_report(report, target)
            else:
                write_cloud(cloud, target)
            out[fmt] = "written"
        except InvalidInputError as exc:
            out[fmt] = "refused: " + str(exc)
        except BaseException as exc:
            out[fmt] = f"raw {type(exc).__name__}: {exc}"
    print(json.dumps(out))
    """
)


@pytest.mark.slow
def test_write_cut_off_half_way_leaves_nothing(tmp_path: Path) -> None:
    formats = [*SUPPORTED_FORMATS, "report"]
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, str(tmp_path), ",".join(formats)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    outcome = json.loads(proc.stdout.strip().splitlines()[-1])
    for fmt in formats:
        assert outcome[fmt].startswith("refused: "), (fmt, outcome[fmt])
        text = outcome[fmt].removeprefix("refused: ")
        assert "\n" not in text
        assert text.startswith(str(tmp_path / fmt)), text
        assert list((tmp_path / fmt).iterdir()) == [], (fmt, text)


def test_small_file_under_the_limit_is_written(tmp_path: Path) -> None:
    """The limit in the test above is what stops the writes: a small cloud passes it."""
    cloud = PointCloud(np.zeros((3, 3)))
    write_cloud(cloud, tmp_path / "s.las")
    assert len(read_cloud(tmp_path / "s.las")) == 3
