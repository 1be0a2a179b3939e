"""Decoding in a forked child: chunks come back in order through two slots of shared memory;
a crash, an abort, a stall, a refusal or a library's error comes back as one exception, and
the child never outlives the block."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import _isolated, _las, read_cloud, write_cloud
from scaffscan.io._common import LibraryFailure

from .conftest import site_cloud

pytestmark = pytest.mark.skipif(not _isolated.CAN_FORK, reason="needs os.fork")

Slot = Callable[[], memoryview]
Filled = Callable[[int], None]


def _no_child_left() -> bool:
    """Whether this process has no child, running or a zombie, left to reap."""
    try:
        os.waitpid(-1, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def _chunks(produce: object, n_chunks: int, slot_bytes: int = 16) -> list[bytes]:
    with _isolated.forked_chunks(
        produce,  # type: ignore[arg-type]
        slot_bytes=slot_bytes,
        n_chunks=n_chunks,
        label="scan.laz",
        library="toy",
    ) as views:
        return [bytes(v) for v in views]


def test_chunks_come_back_in_order() -> None:
    rng = np.random.default_rng(7)
    data = [
        rng.integers(0, 256, int(rng.integers(1, 17)), dtype=np.uint8).tobytes() for _ in range(9)
    ]

    def produce(next_slot: Slot, filled: Filled) -> None:
        for chunk in data:
            slot = next_slot()
            slot[: len(chunk)] = chunk
            filled(len(chunk))

    assert _chunks(produce, len(data)) == data
    assert _no_child_left()


def test_a_check_without_chunks() -> None:
    seen: list[int] = []

    def produce(next_slot: Slot, filled: Filled) -> None:
        seen.append(1)  # in the child: the parent's list stays empty

    assert _chunks(produce, 0) == []
    assert seen == []


def _crash(next_slot: Slot, filled: Filled) -> None:
    slot = next_slot()
    slot[:1] = b"x"
    filled(1)
    os.kill(os.getpid(), signal.SIGSEGV)


def _abort(next_slot: Slot, filled: Filled) -> None:
    os.abort()


@pytest.mark.parametrize(("produce", "name"), [(_crash, "SIGSEGV"), (_abort, "SIGABRT")])
def test_a_signal_death_is_a_library_failure(produce: object, name: str) -> None:
    with pytest.raises(LibraryFailure) as info:
        _chunks(produce, 3)
    assert str(info.value) == (
        f"scan.laz: toy crashed decoding the points ({name}); the file is damaged, export it again"
    )
    assert info.value.fallback  # the other library may read what this one crashed on
    assert _no_child_left()


def _refuse(next_slot: Slot, filled: Filled) -> None:
    raise InvalidInputError("scan.laz: the LAZ chunk 0 declares layers of 9 bytes in all")


def _fail(next_slot: Slot, filled: Filled) -> None:
    raise LibraryFailure("scan.laz: cannot read the LAZ points (lazrs) (IoError)", fallback=False)


def _raise(next_slot: Slot, filled: Filled) -> None:
    raise KeyError("slot")


def test_errors_come_back_as_they_were_raised() -> None:
    with pytest.raises(InvalidInputError, match="declares layers of 9 bytes") as refused:
        _chunks(_refuse, 2)
    assert not isinstance(refused.value, LibraryFailure)  # scaffscan's check: no fallback
    with pytest.raises(LibraryFailure, match=r"\(IoError\)$") as failed:
        _chunks(_fail, 2)
    assert failed.value.fallback is False
    with pytest.raises(LibraryFailure, match=r"cannot decode the points \(toy: 'slot'\)"):
        _chunks(_raise, 2)
    assert _no_child_left()


def test_a_stall_is_stopped(monkeypatch: pytest.MonkeyPatch) -> None:
    def stall(next_slot: Slot, filled: Filled) -> None:
        time.sleep(60)

    monkeypatch.setattr(_isolated, "STALL_S", 0.5)
    t0 = time.monotonic()
    with pytest.raises(LibraryFailure, match=r"toy took over 0.5 s on one chunk"):
        _chunks(stall, 1)
    assert time.monotonic() - t0 < 30  # not the child's 60 s
    assert _no_child_left()


def test_leaving_early_stops_the_child() -> None:
    def forever(next_slot: Slot, filled: Filled) -> None:
        while True:
            next_slot()[:1] = b"y"
            filled(1)

    with _isolated.forked_chunks(
        forever, slot_bytes=4, n_chunks=10**6, label="scan.laz", library="toy"
    ) as views:
        assert bytes(next(iter(views))) == b"y"
    assert _no_child_left()


def test_child_output_stays_off_the_terminal(capfd: pytest.CaptureFixture[str]) -> None:
    def noisy(next_slot: Slot, filled: Filled) -> None:
        os.write(1, b"debug\n")
        os.write(2, b"thread panicked at src/las/point6.rs\n")

    assert _chunks(noisy, 0) == []
    assert capfd.readouterr() == ("", "")


# ------------------------------------------------------------------------- LAZ through it
def test_laz_of_many_chunks_reads_right(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks of 7 points (the slots reused many times, a short last chunk) give the cloud
    written, field for field."""
    cloud = site_cloud(1000)
    p = tmp_path / "s.laz"
    write_cloud(cloud, p)
    monkeypatch.setattr(_las, "_CHUNK", 7)
    got = read_cloud(p)
    np.testing.assert_allclose(got.xyz, cloud.xyz, rtol=0, atol=1e-4)
    for name in cloud.fields:
        np.testing.assert_array_equal(got[name], cloud[name])


def test_laz_without_fork_reads_in_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cloud = site_cloud(300)
    p = tmp_path / "s.laz"
    write_cloud(cloud, p)

    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("forked on a platform without fork")

    monkeypatch.setattr(_las, "CAN_FORK", False)
    monkeypatch.setattr(_las, "forked_chunks", forbidden)
    np.testing.assert_allclose(read_cloud(p).xyz, cloud.xyz, rtol=0, atol=1e-4)


def test_laz_item_sizes_disagreeing_with_the_header_refused(tmp_path: Path) -> None:
    """The LASzip VLR's items (here 30 + 6 bytes of POINT14 + RGB14, plus the extra bytes)
    must make the header's point record: lazrs decodes points of the VLR's size, laspy cuts
    the buffer at the header's."""
    import struct

    p = tmp_path / "s.laz"
    write_cloud(site_cloud(40), p)
    raw = bytearray(p.read_bytes())
    size = struct.unpack_from("<H", raw, 105)[0]
    struct.pack_into("<H", raw, 105, size + 2)
    p.write_bytes(bytes(raw))
    with pytest.raises(InvalidInputError, match=rf"points of {size} bytes but the header says"):
        read_cloud(p)
