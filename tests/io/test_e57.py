"""E57 specifics: several stations, quiet failures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_cloud, write_cloud

from .conftest import CORPUS, needs_corpus, site_cloud


def test_stations_become_scans(tmp_path: Path) -> None:
    cloud = site_cloud(90)
    write_cloud(cloud, tmp_path / "s.e57")
    back = read_cloud(tmp_path / "s.e57")
    assert back["station"].tolist() == cloud["station"].tolist()
    np.testing.assert_allclose(back.xyz, cloud.xyz, atol=0.0005)


@needs_corpus
def test_bad_checksum_prints_nothing(capfd: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(InvalidInputError, match=r"bad-crc\.e57: cannot read the E57 file: "
                       r"checksum mismatch"):  # fmt: skip
        read_cloud(CORPUS / "e57td__bad-crc.e57")
    assert capfd.readouterr().err == ""


def test_garbage_prints_nothing(tmp_path: Path, capfd: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "g.e57"
    p.write_bytes(b"\x00" * 2048)
    with pytest.raises(InvalidInputError, match=r"g\.e57: not an E57 file"):
        read_cloud(p)
    assert capfd.readouterr().err == ""
