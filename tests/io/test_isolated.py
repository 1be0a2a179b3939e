"""Decoding in a forked decoder: chunks come back in order through two slots of shared memory;
a crash, an abort, a stall, a refusal or a library's error comes back as one exception; a
decoder that ended its request cleanly serves the next one, any other is killed and reaped."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable, Iterator
from functools import partial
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


@pytest.fixture(autouse=True)
def _fresh_decoders() -> Iterator[None]:
    """Each test forks its own decoder (after this module is imported: producers are pickled
    by reference) and leaves none behind."""
    _isolated.stop_decoders()
    yield
    _isolated.stop_decoders()


def _no_child_left() -> bool:
    """Whether this process has no child, running or a zombie, left to reap."""
    try:
        os.waitpid(-1, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def _idle_pids() -> list[int]:
    return [h.pid for h in _isolated._IDLE]


def _chunks(produce: object, n_chunks: int, slot_bytes: int = 16) -> list[bytes]:
    with _isolated.forked_chunks(
        produce,  # type: ignore[arg-type]
        slot_bytes=slot_bytes,
        n_chunks=n_chunks,
        label="scan.laz",
        library="toy",
    ) as views:
        return [bytes(v) for v in views]


def _write_all(next_slot: Slot, filled: Filled, *, data: list[bytes]) -> None:
    for chunk in data:
        slot = next_slot()
        slot[: len(chunk)] = chunk
        filled(len(chunk))


def test_chunks_come_back_in_order_and_the_decoder_serves_again() -> None:
    rng = np.random.default_rng(7)
    data = [bytes(rng.integers(0, 256, int(rng.integers(1, 17)), dtype=np.uint8)) for _ in range(9)]
    assert _chunks(partial(_write_all, data=data), len(data)) == data
    (pid,) = _idle_pids()
    assert _chunks(partial(_write_all, data=data[:1]), 1) == data[:1]
    assert _idle_pids() == [pid]  # the same decoder, not a new fork


def _note(next_slot: Slot, filled: Filled, *, seen: list[int]) -> None:
    seen.append(1)  # in the decoder: the reader's list stays empty


def test_a_check_without_chunks() -> None:
    seen: list[int] = []
    assert _chunks(partial(_note, seen=seen), 0) == []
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
    assert _idle_pids() == []
    assert _no_child_left()
    assert _chunks(partial(_write_all, data=[b"ok"]), 1) == [b"ok"]  # a new decoder


def _refuse(next_slot: Slot, filled: Filled) -> None:
    raise InvalidInputError("scan.laz: the LAZ chunk 0 declares layers of 9 bytes in all")


def _fail(next_slot: Slot, filled: Filled) -> None:
    raise LibraryFailure("scan.laz: cannot read the LAZ points (lazrs) (IoError)", fallback=False)


def _raise(next_slot: Slot, filled: Filled) -> None:
    raise KeyError("slot")


def _fail_after(next_slot: Slot, filled: Filled, *, k: int) -> None:
    for _ in range(k):
        next_slot()[:1] = b"z"
        filled(1)
    raise LibraryFailure("scan.laz: cannot read the LAZ points (lazrs) (IoError)", fallback=False)


def test_errors_come_back_as_they_were_raised() -> None:
    with pytest.raises(InvalidInputError, match="declares layers of 9 bytes") as refused:
        _chunks(_refuse, 2)
    assert not isinstance(refused.value, LibraryFailure)  # scaffscan's check: no fallback
    (pid,) = _idle_pids()  # an error ends the request cleanly: the decoder serves again
    with pytest.raises(LibraryFailure, match=r"\(IoError\)$") as failed:
        _chunks(_fail, 2)
    assert failed.value.fallback is False
    with pytest.raises(LibraryFailure, match=r"cannot decode the points \(toy: 'slot'\)"):
        _chunks(_raise, 2)
    assert _idle_pids() == [pid]


def test_slots_given_back_before_an_error_are_skipped() -> None:
    """An error after slots were given back leaves them unread; the next request must not
    take them for its own."""
    with pytest.raises(LibraryFailure, match="IoError"):
        _chunks(partial(_fail_after, k=4), 9)
    data = [bytes([k]) * 3 for k in range(6)]
    assert _chunks(partial(_write_all, data=data), 6) == data


def _stall(next_slot: Slot, filled: Filled) -> None:
    time.sleep(60)


def test_a_stall_is_stopped(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_isolated, "STALL_S", 0.5)
    t0 = time.monotonic()
    with pytest.raises(LibraryFailure, match=r"toy took over 0.5 s on one chunk"):
        _chunks(_stall, 1)
    assert time.monotonic() - t0 < 30  # not the decoder's 60 s
    assert _idle_pids() == []
    assert _no_child_left()


def _forever(next_slot: Slot, filled: Filled) -> None:
    while True:
        next_slot()[:1] = b"y"
        filled(1)


def test_leaving_early_stops_the_decoder() -> None:
    with _isolated.forked_chunks(
        _forever, slot_bytes=4, n_chunks=10**6, label="scan.laz", library="toy"
    ) as views:
        assert bytes(next(iter(views))) == b"y"
    assert _idle_pids() == []
    assert _no_child_left()


def test_a_large_reader_keeps_no_decoder(monkeypatch: pytest.MonkeyPatch) -> None:
    """A decoder pins the pages the reader had when it forked: above the bound, none is kept."""
    monkeypatch.setattr(_isolated, "KEEP_BELOW_BYTES", 1)
    assert _chunks(partial(_write_all, data=[b"a"]), 1) == [b"a"]
    assert _idle_pids() == []
    assert _no_child_left()


def _noisy(next_slot: Slot, filled: Filled) -> None:
    os.write(1, b"debug\n")
    os.write(2, b"thread panicked at src/las/point6.rs\n")


def test_decoder_output_stays_off_the_terminal(capfd: pytest.CaptureFixture[str]) -> None:
    assert _chunks(_noisy, 0) == []
    assert capfd.readouterr() == ("", "")


def _holds_fd(next_slot: Slot, filled: Filled, *, fd: int) -> None:
    try:
        os.fstat(fd)
    except OSError:
        return
    raise KeyError(f"fd {fd} is open")


def test_the_reader_s_files_are_not_held_by_the_decoder(tmp_path: Path) -> None:
    """A pipe the reader holds (a watchdog's) must reach end of file when the reader dies:
    the decoder closes every descriptor but its own."""
    r, w = os.pipe()
    try:
        assert _chunks(partial(_holds_fd, fd=w), 0) == []
    finally:
        os.close(r)
        os.close(w)


def test_a_forked_child_of_the_reader_forks_its_own_decoder() -> None:
    assert _chunks(partial(_write_all, data=[b"p"]), 1) == [b"p"]
    (pid,) = _idle_pids()
    r, w = os.pipe()
    child = os.fork()
    if child == 0:  # pragma: no cover - the forked child
        ok = _idle_pids() == [] and _chunks(partial(_write_all, data=[b"c"]), 1) == [b"c"]
        os.write(w, b"1" if ok and _idle_pids() != [pid] else b"0")
        os._exit(0)
    os.close(w)
    said = os.read(r, 1)
    os.close(r)
    os.waitpid(child, 0)
    assert said == b"1"
    assert _idle_pids() == [pid]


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


def test_a_relative_path_is_read_where_the_reader_stands_now(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The decoder kept from a read in one folder reads a relative path given after the reader
    changed folder from the reader's folder, not from the one it was forked in."""
    first, second = tmp_path / "a", tmp_path / "b"
    first.mkdir()
    second.mkdir()
    write_cloud(site_cloud(400, seed=1), first / "s.laz")
    want = site_cloud(900, seed=2)
    write_cloud(want, second / "s.laz")
    monkeypatch.chdir(first)
    assert len(read_cloud("s.laz")) == 400  # the decoder is forked here and kept
    monkeypatch.chdir(second)
    got = read_cloud("s.laz")
    np.testing.assert_allclose(got.xyz, want.xyz, rtol=0, atol=1e-4)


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
