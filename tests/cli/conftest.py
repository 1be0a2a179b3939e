"""Running the command line in-process, and reading its one-line errors; the simulated site
that test_inspect.py and test_rules_cli.py both inspect, written and inspected once."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from scaffscan.cli import main


def _run(argv: Sequence[str]) -> tuple[int, str]:
    buf = io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("COLUMNS", "200")
        with contextlib.redirect_stdout(buf):
            code = main(list(argv))
    return code, buf.getvalue()


def _error_line(capsys: Any) -> str:
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.strip()]
    assert len(err) == 1, err
    assert err[0].startswith("scaffscan: error: ")
    assert "Traceback" not in err[0]
    return str(err[0])


@pytest.fixture(scope="session")
def run_cli() -> Callable[[Sequence[str]], tuple[int, str]]:
    """``run_cli(argv)``: the exit code and what the CLI printed on stdout (200 columns)."""
    return _run


@pytest.fixture(scope="session")
def error_line() -> Callable[[Any], str]:
    """``error_line(capsys)``: stderr's one line, checked to be a one-line error."""
    return _error_line


@pytest.fixture(scope="session")
def synth_site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``scaffscan synth``: 2 bays x 1 lift scanned at 0.15 degrees, at site-grid coordinates,
    yaw 20, tilt 1 (seed 8), as ``site.laz`` (``site.truth.json`` beside it)."""
    out = tmp_path_factory.mktemp("site") / "site.laz"
    argv = ["synth", "--bays", "2", "--lifts", "1", "--resolution", "0.15", "--site-grid"]
    argv += ["--yaw", "20", "--tilt", "1.0", "--seed", "8", "--out", str(out)]
    assert _run(argv)[0] == 0
    return out


@pytest.fixture(scope="session")
def inspected_site(synth_site: Path) -> tuple[Path, str]:
    """``scaffscan inspect`` of :func:`synth_site` with the default rule pack: the report.json
    path and what it printed."""
    out = synth_site.parent / "inspected"
    code, text = _run(["inspect", str(synth_site), "--out", str(out)])
    assert code == 0
    return out / "report.json", text
