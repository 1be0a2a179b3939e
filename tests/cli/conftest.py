"""Running the command line in-process, and reading its one-line errors."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable, Sequence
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
