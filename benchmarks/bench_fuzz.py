"""Benchmark: fuzz every point-cloud reader with mutated real files; count crashes and hangs.

Seeds are the shared corpus of real files from other tools (``../shared/data/io-corpus`` or
``SCAFFSCAN_IO_CORPUS``; its LAS / LAZ over 64 kB cut to their first 40 points) and small files
made here: a LAS and a LAZ of 40 points in every point format 0-10 (extra bytes in some, an EVLR
in some), E57 with and without poses, colour and intensity (one with two scans), and what
``write_cloud`` writes in each format. LAS and LAZ are fuzzed as separate formats. Each input is
one seeded mutation of one seed file: bit flips, bytes set to 0x00 / 0xFF / random, a truncation
at a section boundary (the end of a header, a VLR, a page, a row) or anywhere, a header field
set to 0, its maximum, a random value or one off (binary fields by offset: the LAS header, each
VLR's length, the LASzip VLR, the LAZ chunk-table offset; numbers in PLY / PCD headers and the
E57 XML as text; E57 page checksums recomputed so the change gets past them), and blocks cut,
doubled or inserted. Input ``i`` of a format has its own rng (:func:`input_rng`), so any input
can be made again from its index.

A worker process makes the inputs and reads each with :func:`scaffscan.io.read_cloud`
in-process, under an address-space limit, reporting each as it finishes; the parent is the
watchdog (a read past the per-input timeout is a hang) and starts a fresh worker after a crash
or a hang. Each input is classed:

``ok``
    a PointCloud: xyz float64 of shape (n, 3), finite, fields of length n.
``refused``
    an ``InvalidInputError`` / ``UnsupportedFormatError`` of one line starting with the path.
``contract``
    anything else escaped, or the message is not one line naming the file (a bug).
``crash`` / ``hang`` / ``memory``
    the worker died (a signal), ran past the timeout, or needed more memory than the limit
    (no input here is over 400 kB: no honest read needs gigabytes).

``noisy`` counts inputs on which a library printed to stdout / stderr (the user would see it).
Inputs that crash, hang, break the contract or run out of memory are saved under
``benchmarks/results/fuzz_findings/``; each becomes a regression test.

Writes ``benchmarks/results/bench_fuzz.json`` and ``bench_fuzz.md`` and prints one summary line.
Run it as ``python benchmarks/bench_fuzz.py [--per-format N] [--counts las=N,...] [--seed S]
[--quick] [--formats las,laz,...]``; the results are rewritten every 5000 inputs, so a long run
that is stopped keeps what it read. Formats can run side by side, each with ``--out STEM``, and
be joined with ``--merge STEM,STEM``.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import multiprocessing as mp
import os
import re
import resource
import struct
import sys
import tempfile
import time
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
FINDINGS = RESULTS / "fuzz_findings"
CORPUS = Path(
    os.environ.get("SCAFFSCAN_IO_CORPUS") or HERE.parent / ".." / "shared" / "data" / "io-corpus"
)
GROUPS: dict[str, tuple[str, ...]] = {
    "las": (".las",),
    "laz": (".laz",),
    "ply": (".ply",),
    "pcd": (".pcd",),
    "e57": (".e57",),
    "text": (".xyz", ".pts", ".csv", ".txt"),
}
TIMEOUT_S = 10.0
"""Per-input limit: every seed reads in well under 0.5 s; 10 s is a hang, not a slow read."""
MEMORY_BYTES = 2 << 30
"""Address space a worker may add to what it holds after its imports."""
MAX_SEED_BYTES = 400_000


# ------------------------------------------------------------------------------------ seeds
SMALL_SEED_BYTES = 64_000
"""Corpus LAS / LAZ files above this are cut to their first points (laspy rewrites them with
their VLRs, point format and extra bytes); larger E57 seeds are kept whole but fuzzed a quarter
as often as the others (each read of them costs as much as ten small ones)."""
SEED_POINTS = 40


def _seed_cloud(rng: np.random.Generator, n: int = SEED_POINTS) -> Any:
    from scaffscan.cloud import PointCloud

    return PointCloud(
        np.c_[835000 + rng.uniform(0, 9, n), 817000 + rng.uniform(0, 3, n), rng.uniform(0, 9, n)],
        {
            "intensity": rng.integers(0, 4096, n),
            "rgb": rng.integers(0, 256, (n, 3)),
            "station": np.sort(rng.integers(0, 2, n)),
            "hits": rng.integers(0, 9, (n, 2)).astype(np.int32),
        },
    )


def _las_point_formats(workdir: Path, rng: np.random.Generator) -> list[Path]:
    """A LAS and a LAZ of SEED_POINTS points in every point format 0-10 (LAS 1.2 for 0-3, 1.3
    for 4-5, 1.4 for 6-10), every standard dimension set; extra bytes (a scalar and a
    3-element array) in formats 1, 3, 6 and 8; an EVLR in the LAS 1.4 files of formats 7-10."""
    import laspy
    from laspy.vlrs.vlrlist import VLRList

    out = []
    n = SEED_POINTS
    for pf in range(11):
        version = "1.2" if pf <= 3 else "1.3" if pf <= 5 else "1.4"
        header = laspy.LasHeader(point_format=pf, version=version)
        header.scales = [0.001, 0.001, 0.001]
        header.offsets = [835000.0, 817000.0, 0.0]
        if pf in (1, 3, 6, 8):
            header.add_extra_dim(laspy.ExtraBytesParams(name="range", type="f4"))
            header.add_extra_dim(laspy.ExtraBytesParams(name="echo", type="3u2"))
        las = laspy.LasData(header)
        las.x = 835000 + rng.uniform(0, 9, n)
        las.y = 817000 + rng.uniform(0, 3, n)
        las.z = rng.uniform(0, 9, n)
        for dim in las.point_format.dimensions:
            if dim.name in ("X", "Y", "Z") or dim.name in las.point_format.extra_dimension_names:
                continue
            kind = np.dtype(dim.dtype) if dim.dtype is not None else None
            if dim.name == "gps_time":
                las[dim.name] = np.sort(rng.uniform(0, 1e6, n))
            elif dim.name in ("return_number", "number_of_returns"):
                las[dim.name] = rng.integers(1, 4 if pf < 6 else 8, n)
            elif kind is not None and kind.kind in "ui":
                hi = min(int(np.iinfo(kind).max), (1 << dim.num_bits) - 1 if dim.num_bits else 255)
                las[dim.name] = rng.integers(0, min(hi, 250) + 1, n).astype(kind)
            elif kind is not None and kind.kind == "f":
                las[dim.name] = rng.uniform(0, 100, n).astype(kind)
        if "range" in las.point_format.extra_dimension_names:
            las["range"] = rng.uniform(0, 80, n).astype(np.float32)
            las["echo"] = rng.integers(0, 9, (n, 3)).astype(np.uint16)
        for compress in (False, True):
            las.evlrs = VLRList()
            if pf >= 7 and not compress:
                evlr = laspy.VLR(user_id="fuzz", record_id=7, description="an evlr",
                                 record_data=b"e" * 90)  # fmt: skip
                las.evlrs.append(evlr)
            p = workdir / f"pf{pf}.{'laz' if compress else 'las'}"
            las.write(p, do_compress=compress)
            out.append(p)
    return out


def _trimmed_las(src: Path, workdir: Path) -> Path | None:
    """The corpus file ``src`` cut to its first SEED_POINTS points, rewritten by laspy with
    the same version, point format, VLRs and compression."""
    import laspy

    try:
        las = laspy.read(src)
        las.points = las.points[:SEED_POINTS]
        out = workdir / f"trimmed__{src.name}"
        las.write(out, do_compress=src.suffix.lower() == ".laz")
    except Exception:  # a corpus file laspy cannot rewrite: left out
        return None
    return out


def _e57_variants(workdir: Path, rng: np.random.Generator) -> list[Path]:
    """E57 files of SEED_POINTS points each: xyz only; with intensity; with colour; with both
    and a rotated, translated pose; two scans with different poses and an invalid point."""
    import pye57

    n = SEED_POINTS

    def scan(fields: tuple[str, ...]) -> dict[str, Any]:
        d: dict[str, Any] = {c: rng.uniform(-5, 5, n) for c in ("cartesianX", "cartesianY",
                                                                 "cartesianZ")}  # fmt: skip
        if "intensity" in fields:
            d["intensity"] = rng.uniform(0, 1, n).astype(np.float32)
        if "rgb" in fields:
            for c in ("colorRed", "colorGreen", "colorBlue"):
                d[c] = rng.integers(0, 256, n).astype(np.uint8)
        if "invalid" in fields:
            d["cartesianInvalidState"] = (np.arange(n) == 3).astype(np.int8)
        return d

    turn = np.array([np.cos(0.3), 0.0, 0.0, np.sin(0.3)])  # 34 degrees about z
    ident = np.array([1.0, 0.0, 0.0, 0.0])
    specs = {
        "xyz": [((), ident, np.zeros(3))],
        "intensity": [(("intensity",), ident, np.zeros(3))],
        "colour": [(("rgb",), ident, np.array([835000.0, 817000.0, 3.0]))],
        "posed": [(("intensity", "rgb"), turn, np.array([835000.0, 817000.0, 3.0]))],
        "two_scans": [(("intensity",), ident, np.array([10.0, 0.0, 0.0])),
                      (("intensity", "invalid"), turn, np.array([-4.0, 2.0, 1.0]))],
    }  # fmt: skip
    out = []
    for name, scans in specs.items():
        p = workdir / f"{name}.e57"
        e57 = pye57.E57(str(p), mode="w")
        try:
            for k, (fields, rotation, translation) in enumerate(scans):
                e57.write_scan_raw(scan(fields), name=f"scan {k}", rotation=rotation,
                                   translation=translation)  # fmt: skip
        finally:
            e57.close()
        out.append(p)
    return out


def seed_files(corpus: Path | None, workdir: Path) -> dict[str, list[Path]]:
    """The seed files of each format group: the corpus's (large LAS / LAZ cut to their first
    points), then the ones made here: every LAS point format, compressed and not, E57 with and
    without poses, colour and intensity, and what ``write_cloud`` writes in each format."""
    from scaffscan.io import _pcd, write_cloud

    out: dict[str, list[Path]] = {g: [] for g in GROUPS}
    workdir.mkdir(parents=True, exist_ok=True)
    group_of = {s: g for g, suffixes in GROUPS.items() for s in suffixes}
    if corpus is not None and corpus.is_dir():
        for p in sorted(corpus.iterdir()):
            g = group_of.get(p.suffix.lower())
            if g is None or p.stat().st_size > MAX_SEED_BYTES:
                continue
            if g in ("las", "laz") and p.stat().st_size > SMALL_SEED_BYTES:
                trimmed = _trimmed_las(p, workdir)
                if trimmed is not None:
                    out[g].append(trimmed)
                continue
            out[g].append(p)
    rng = np.random.default_rng(20261222)
    for p in _las_point_formats(workdir, rng):
        out[group_of[p.suffix]].append(p)
    out["e57"] += _e57_variants(workdir, rng)
    cloud = _seed_cloud(rng)
    for fmt in ("las", "laz", "ply", "pcd", "e57", "xyz", "pts", "csv"):
        p = workdir / f"scaffscan.{fmt}"
        write_cloud(cloud, p)
        out[group_of[p.suffix]].append(p)
    p = workdir / "scaffscan_lzf.pcd"
    _pcd.write_pcd(cloud, p, str(p), data="binary_compressed")
    out["pcd"].append(p)
    return out


def schedule(seeds: list[Path]) -> list[int]:
    """Seed indices in the order fuzzed, round robin: a seed over SMALL_SEED_BYTES once per
    round, the others four times."""
    rounds = [[k for k, p in enumerate(seeds) if r == 0 or p.stat().st_size <= SMALL_SEED_BYTES]
              for r in range(4)]  # fmt: skip
    return [k for r in rounds for k in r]


# --------------------------------------------------------------------------------- mutation
def _u(fmt: str) -> int:
    return (1 << (8 * struct.calcsize(fmt))) - 1


def las_fields(data: bytes) -> list[tuple[int, str]]:
    """(offset, struct format) of the LAS header fields and of each VLR's length."""
    fields = [(94, "<H"), (96, "<I"), (100, "<I"), (104, "<B"), (105, "<H"), (107, "<I"),
              (131, "<d"), (139, "<d"), (147, "<d"), (179, "<d"), (187, "<d"),
              (235, "<Q"), (243, "<I"), (247, "<Q")]  # fmt: skip
    if len(data) >= 104:
        size, offset = struct.unpack_from("<HI", data, 94)
        pos = size
        for _ in range(32):
            if pos + 54 > min(offset, len(data)):
                break
            fields.append((pos + 20, "<H"))
            if data[pos + 2 : pos + 16].startswith(b"laszip encoded"):
                fields += [(pos + 54, "<H"), (pos + 54 + 12, "<I"), (pos + 54 + 32, "<H")]
            pos += 54 + struct.unpack_from("<H", data, pos + 20)[0]
        if offset + 8 <= len(data):
            fields.append((offset, "<q"))  # a LAZ chunk table's offset
    return [(o, f) for o, f in fields if o + struct.calcsize(f) <= len(data)]


def boundaries(data: bytes, group: str) -> list[int]:
    """Byte offsets where a section ends: headers, VLRs, pages, rows."""
    out = {0, len(data)}
    if group in ("las", "laz") and len(data) >= 104:
        size, offset = struct.unpack_from("<HI", data, 94)
        out |= {4, 94, 100, 107, 227, size, offset, offset + 8}
        out |= {o for o, _ in las_fields(data)}
    elif group == "e57":
        out |= set(range(48, len(data), 1024)) | set(range(1024, len(data), 1024))
    else:
        lines = [m.end() for m in re.finditer(rb"\n", data[:65536])]
        out |= set(lines[:200])
        for key in (
            b"end_header\n",
            b"DATA ascii\n",
            b"DATA binary\n",
            b"DATA binary_compressed\n",
        ):
            k = data.find(key)
            if k >= 0:
                out.add(k + len(key))
    return sorted(o for o in out if 0 <= o <= len(data))


_CRC_TABLE: list[int] = []


def crc32c(data: bytes) -> int:
    """CRC-32C (Castagnoli), the checksum of every E57 page (big-endian in its last 4 bytes)."""
    if not _CRC_TABLE:
        for i in range(256):
            c = i
            for _ in range(8):
                c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
            _CRC_TABLE.append(c)
    c = 0xFFFFFFFF
    for b in data:
        c = _CRC_TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def fix_e57_pages(buf: bytearray, touched: list[int]) -> None:
    """Recompute the checksum of each 1 kB page holding a byte in ``touched``."""
    for page in sorted({pos // 1024 for pos in touched}):
        lo = page * 1024
        if lo + 1024 <= len(buf):
            struct.pack_into(">I", buf, lo + 1020, crc32c(bytes(buf[lo : lo + 1020])))


_NUMBER = re.compile(rb"(?<![\w.])-?\d+(?:\.\d+)?(?![\w.])")


def _text_number(rng: np.random.Generator) -> bytes:
    choices = [b"0", b"-1", b"1", b"2147483647", b"2147483648", b"4294967295", b"4294967296",
               b"9223372036854775807", b"18446744073709551616", b"1000000000000", b"-99999",
               b"1e308", b"nan", str(int(rng.integers(0, 1 << 31))).encode()]  # fmt: skip
    return choices[int(rng.integers(len(choices)))]


def _header_region(data: bytes, group: str) -> tuple[int, int]:
    if group == "e57" and len(data) >= 48:
        off, length = struct.unpack_from("<QQ", data, 24)
        off = min(off, len(data))
        return off, min(len(data), off + length + length // 255 + 8)
    for key in (b"end_header", b"\nDATA "):
        k = data.find(key)
        if 0 <= k < 1 << 20:
            return 0, k + len(key)
    return 0, min(len(data), 4096)


def mutate(data: bytes, group: str, rng: np.random.Generator) -> tuple[bytes, str]:
    """One mutation of ``data``: the new bytes and a short description of what changed."""
    buf = bytearray(data)
    size = len(buf)
    kind = str(rng.choice(["flip", "bytes", "truncate", "field", "splice"],
                          p=[0.25, 0.15, 0.2, 0.3, 0.1]))  # fmt: skip
    head = min(size, 512)
    if kind == "flip":
        k = int(rng.integers(1, 9))
        spots = []
        for _ in range(k):
            pos = (
                int(rng.integers(head))
                if rng.random() < 0.6 or size == head
                else int(rng.integers(size))
            )
            buf[pos] ^= 1 << int(rng.integers(8))
            spots.append(pos)
        desc = f"flip {k} bits at {sorted(spots)}"
        touched = spots
    elif kind == "bytes":
        n = int(rng.integers(1, 17))
        pos = int(rng.integers(max(size - n, 1)))
        fill = int(rng.choice([0, 255, -1]))
        new = rng.integers(0, 256, n).astype(np.uint8).tobytes() if fill < 0 else bytes([fill]) * n
        buf[pos : pos + n] = new
        desc = f"set {n} bytes at {pos} to {'random' if fill < 0 else hex(fill)}"
        touched = [pos, pos + n - 1]
    elif kind == "truncate":
        cuts = boundaries(data, group)
        cut = int(rng.choice(cuts)) + int(rng.choice([0, 0, -1, 1]))
        if rng.random() < 0.25:
            cut = int(rng.integers(size + 1))
        cut = min(max(cut, 1), size)
        return bytes(buf[:cut]), f"truncate at {cut} of {size}"
    elif kind == "field":
        binary = las_fields(data) if group in ("las", "laz") else []
        if group == "e57" and size >= 48:
            binary = [(16, "<Q"), (24, "<Q"), (32, "<Q"), (40, "<Q")]
        lo, hi = _header_region(data, group)
        numbers = list(_NUMBER.finditer(bytes(buf[lo:hi])))
        if binary and (not numbers or rng.random() < 0.5):
            off, fmt = binary[int(rng.integers(len(binary)))]
            old = struct.unpack_from(fmt, buf, off)[0]
            if fmt.endswith("d"):
                floats = [0.0, -1.0, 1e-300, 1e300, np.nan, np.inf, old * 1e6]
                value: Any = floats[int(rng.integers(len(floats)))]
            else:
                top = _u(fmt) if fmt[-1].isupper() or fmt[-1] == "B" else _u(fmt) >> 1
                options = [0, top, int(rng.integers(0, top, dtype=np.uint64)),
                           min(old + 1, top), max(old - 1, 0)]  # fmt: skip
                value = options[int(rng.integers(len(options)))]
            struct.pack_into(fmt, buf, off, value)
            desc = f"header field at {off} ({fmt}) {old} -> {value}"
            touched = [off, off + struct.calcsize(fmt) - 1]
        elif numbers:
            m = numbers[int(rng.integers(len(numbers)))]
            new = _text_number(rng)
            if group == "e57":  # keep the XML's length: pad or cut the number in place
                new = new[: m.end() - m.start()].rjust(m.end() - m.start(), b"0")
            buf[lo + m.start() : lo + m.end()] = new
            desc = f"header number at {lo + m.start()} {m.group().decode()} -> {new.decode()}"
            touched = [lo + m.start(), lo + m.start() + len(new) - 1]
        else:
            return mutate(data, group, rng)
    else:
        n = int(rng.integers(1, 65))
        pos = int(rng.integers(size))
        op = str(rng.choice(["cut", "double", "insert"]))
        if op == "cut":
            del buf[pos : pos + n]
        elif op == "double":
            buf[pos:pos] = buf[pos : pos + n]
        else:
            buf[pos:pos] = rng.integers(0, 256, n).astype(np.uint8).tobytes()
        desc = f"{op} {n} bytes at {pos}"
        touched = [pos]  # the size changed: the E57 length check refuses it, no checksum fixed
    if group == "e57" and len(buf) == size and rng.random() < 0.7:
        fix_e57_pages(buf, touched)
        desc += " (page checksums fixed)"
    return bytes(buf), desc


# ----------------------------------------------------------------------------------- worker
def classify(path: Path, run: Callable[[Path], Any]) -> tuple[str, str]:
    """Read ``path`` and class the outcome (see the module docstring)."""
    from scaffscan.cloud import PointCloud
    from scaffscan.errors import InvalidInputError, UnsupportedFormatError

    label = os.fspath(path)
    try:
        cloud = run(path)
    except (InvalidInputError, UnsupportedFormatError) as exc:
        text = str(exc)
        if "not enough memory" in text:
            return "memory", text
        if "\n" in text or not text.startswith(label + ": "):
            return "contract", f"message not one line naming the file: {text[:300]!r}"
        return "refused", text.removeprefix(label + ": ")[:160]
    except BaseException as exc:  # what the contract forbids: reported, not raised
        if isinstance(exc, KeyboardInterrupt):
            raise
        return "contract", f"{type(exc).__module__}.{type(exc).__name__}: {str(exc)[:300]}"
    if not isinstance(cloud, PointCloud):
        return "contract", f"returned {type(cloud)!r}"
    xyz = cloud.xyz
    if xyz.dtype != np.float64 or xyz.ndim != 2 or xyz.shape[1] != 3:
        return "contract", f"xyz {xyz.dtype} {xyz.shape}"
    if not np.isfinite(xyz).all():
        return "contract", "non-finite coordinates returned"
    if any(len(v) != len(xyz) for v in cloud.fields.values()):
        return "contract", "a field's length differs from the point count"
    return "ok", f"{len(xyz)} points"


def input_rng(seed: int, group: str, i: int) -> np.random.Generator:
    """The rng of input ``i`` of ``group``: each input's mutation can be made again alone."""
    return np.random.default_rng([seed, list(GROUPS).index(group), i])


Mutator = Callable[[bytes, str, np.random.Generator], tuple[bytes, str]]


@dataclass(frozen=True)
class Job:
    """Inputs ``start`` to ``stop`` of a group: input ``i`` is one mutation of seed
    ``order[i % len(order)]`` made with :func:`input_rng`."""

    group: str
    seeds: tuple[str, ...]
    order: tuple[int, ...]
    seed: int
    start: int
    stop: int
    mutator: Mutator | None = None  # :func:`mutate` unless given


Result = tuple[int, str, str, float, bool, str]
"""(input index, outcome, detail, seconds, noisy, mutation)."""


def make_input(job: Job, blobs: list[bytes], i: int) -> tuple[bytes, str, int]:
    """The bytes, the mutation's description and the seed index of input ``i`` of ``job``."""
    k = job.order[i % len(job.order)]
    data, desc = (job.mutator or mutate)(blobs[k], job.group, input_rng(job.seed, job.group, i))
    return data, desc, k


def _read_one(
    path: Path, reader: Callable[[Path], Any], noise: int, slot: Any
) -> tuple[str, str, float, bool]:
    os.ftruncate(noise, 0)
    os.lseek(noise, 0, os.SEEK_SET)
    t0 = time.perf_counter()
    outcome, detail = classify(path, reader)
    seconds = time.perf_counter() - t0
    sys.stdout.flush()
    sys.stderr.flush()
    slot[1] = 0.0  # idle: the watchdog stops counting
    noisy = os.fstat(noise).st_size > 0
    if noisy:
        os.lseek(noise, 0, os.SEEK_SET)
        said = os.read(noise, 300).decode("utf-8", "replace").strip().splitlines()
        detail += f" [printed: {said[0] if said else ''}]"
    return outcome, detail, seconds, noisy


def _worker(
    conn: Connection,
    noise_path: str,
    reader: Callable[[Path], Any] | None,
    parent_end: Connection,
    slot: Any,
) -> None:
    """Read inputs until told to stop. ``slot`` is shared with the parent: the index of the
    input in hand and the monotonic time it was started (0 while idle), for the watchdog."""
    import faulthandler

    parent_end.close()  # the fork's copy: without it, the parent's death would never reach recv

    faulthandler.disable()  # a crash is the parent's to report, not a dump on the terminal
    if reader is None:
        from scaffscan.io import read_cloud as reader

    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _vm_size() + MEMORY_BYTES
    if hard == resource.RLIM_INFINITY or limit < hard:
        resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    noise = os.open(noise_path, os.O_RDWR | os.O_CREAT | os.O_TRUNC)
    workdir = Path(noise_path).parent
    sys.stdout.flush()
    sys.stderr.flush()
    os.dup2(noise, 1)
    os.dup2(noise, 2)
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        kind, what = msg
        if kind == "read":
            slot[0], slot[1] = -1.0, time.monotonic()
            conn.send(_read_one(Path(what), reader, noise, slot))
            continue
        job: Job = what
        blobs = [Path(p).read_bytes() for p in job.seeds]
        for i in range(job.start, job.stop):
            slot[0], slot[1] = float(i), time.monotonic()
            data, desc, k = make_input(job, blobs, i)
            target = workdir / f"input{Path(job.seeds[k]).suffix}"
            target.write_bytes(data)
            conn.send((i, *_read_one(target, reader, noise, slot), desc))
        conn.send(None)


def _vm_size() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


class Runner:
    """A worker process that reads inputs, restarted after a crash or a hang.

    The worker makes each mutation itself and reads it in-process; it reports every input as it
    finishes, without waiting for the parent, so an input costs no round trip between the two
    processes (on a loaded machine each one waits for the scheduler). The parent is the
    watchdog: it wakes at least every ``tick_s``, and kills the worker when the input in hand
    has run past ``timeout_s`` (a hang) or finds it dead (a crash); the next input goes to a
    fresh worker.
    """

    def __init__(
        self,
        workdir: Path,
        timeout_s: float = TIMEOUT_S,
        reader: Callable[[Path], Any] | None = None,
        tick_s: float = 0.25,
    ) -> None:
        self.workdir = workdir
        self.timeout_s = timeout_s
        self.reader = reader  # read_cloud unless given (the worker is forked: any callable)
        self.tick_s = tick_s
        self._ctx = mp.get_context("fork")
        self._proc: Any = None
        self._conn: Connection | None = None
        self._slot: Any = self._ctx.RawArray("d", 2)
        self.starts = 0

    def _start(self) -> None:
        parent, child = self._ctx.Pipe()
        noise = os.fspath(self.workdir / "noise.txt")
        self._slot[0], self._slot[1] = -1.0, 0.0
        self._proc = self._ctx.Process(
            target=_worker, args=(child, noise, self.reader, parent, self._slot), daemon=True
        )
        with warnings.catch_warnings():
            # Python >= 3.12 warns that fork() in a threaded process may deadlock; the worker
            # only reads files, and a deadlock would show as a hang, which the parent detects
            warnings.simplefilter("ignore", DeprecationWarning)
            self._proc.start()
        child.close()
        self._conn = parent
        self.starts += 1

    def _ensure(self) -> Connection:
        if self._proc is None or not self._proc.is_alive():
            self._start()
        assert self._conn is not None
        return self._conn

    def _overdue(self) -> bool:
        """Whether the input in hand has run past the timeout (read twice: not mid-update)."""
        started = self._slot[1]
        if not started or time.monotonic() - started <= self.timeout_s:
            return False
        return bool(self._slot[1] == started)

    def _dead(self) -> tuple[int, str, float]:
        """Index of the input in hand, how the worker ended and the seconds that input ran;
        the worker is gone after."""
        index = int(self._slot[0])
        started = self._slot[1]
        ran = time.monotonic() - started if started else 0.0
        overdue = self._overdue()
        if self._proc is not None and self._proc.is_alive():
            self._proc.kill()
        if self._proc is not None:
            self._proc.join(5)
        code = self._proc.exitcode if self._proc is not None else None
        self._proc = None
        if overdue:
            return index, f"no answer in {self.timeout_s:g} s", ran
        return index, f"worker exit code {code}", ran

    def read(self, path: Path) -> tuple[str, str, float, bool]:
        """(outcome, detail, seconds, noisy) for one input file."""
        conn = self._ensure()
        t0 = time.perf_counter()
        conn.send(("read", os.fspath(path)))
        while not conn.poll(self.tick_s):
            if self._overdue():
                _, detail, _ = self._dead()
                return "hang", detail, time.perf_counter() - t0, False
        try:
            return conn.recv()  # type: ignore[no-any-return]
        except (EOFError, ConnectionResetError):
            _, detail, _ = self._dead()
            return "crash", detail, time.perf_counter() - t0, False

    def run(self, job: Job) -> Iterator[Result]:
        """The results of inputs ``job.start`` to ``job.stop``, in order; an input that
        crashes or hangs the worker is reported as such and the rest go to a fresh worker."""
        blobs: list[bytes] | None = None
        i = job.start
        while i < job.stop:
            conn = self._ensure()
            conn.send(("fuzz", replace(job, start=i)))
            while True:
                lost: tuple[int, str, float] | None = None
                if conn.poll(self.tick_s):
                    time.sleep(0.01)  # let results gather: one wake-up for several inputs
                    try:
                        while conn.poll(0):
                            msg = conn.recv()
                            if msg is None:
                                break
                            yield msg
                            i = msg[0] + 1
                    except (EOFError, ConnectionResetError, OSError):
                        lost = self._dead()
                    else:
                        if msg is None:
                            i = job.stop
                            break
                        continue
                elif self._overdue():
                    try:  # what finished before the input in hand is in the pipe
                        while conn.poll(0):
                            msg = conn.recv()
                            if msg is not None:
                                yield msg
                    except (EOFError, ConnectionResetError, OSError):
                        pass
                    lost = self._dead()
                else:
                    continue
                index, detail, ran = lost
                index = max(index, i)
                if blobs is None:
                    blobs = [Path(p).read_bytes() for p in job.seeds]
                _, desc, _ = make_input(job, blobs, index)
                outcome = "hang" if detail.startswith("no answer") else "crash"
                yield index, outcome, detail, ran, False, desc
                i = index + 1
                break

    def _kill(self) -> None:
        if self._proc is not None:
            self._proc.kill()
            self._proc.join(5)
        self._proc = None

    def close(self) -> None:
        if self._proc is not None and self._proc.is_alive() and self._conn is not None:
            with contextlib.suppress(OSError):
                self._conn.send(None)
            self._proc.join(5)
        self._kill()


@contextlib.contextmanager
def runner(
    workdir: Path, timeout_s: float = TIMEOUT_S, reader: Callable[[Path], Any] | None = None
) -> Iterator[Runner]:
    """A :class:`Runner`, closed at the end."""
    r = Runner(workdir, timeout_s, reader)
    try:
        yield r
    finally:
        r.close()


# --------------------------------------------------------------------------------- campaign
BAD = ("contract", "crash", "hang", "memory")


@dataclass
class GroupResult:
    group: str
    seeds: list[str]
    n: int = 0
    outcomes: Counter[str] = field(default_factory=Counter)
    by_mutation: dict[str, Counter[str]] = field(default_factory=dict)
    noisy: int = 0
    seconds: list[float] = field(default_factory=list)
    findings: list[dict[str, Any]] = field(default_factory=list)
    noisy_examples: list[dict[str, Any]] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        s = np.asarray(self.seconds) if self.seconds else np.zeros(1)
        return {
            "inputs": self.n,
            "seeds": self.seeds,
            "outcomes": dict(self.outcomes),
            "by_mutation": {k: dict(v) for k, v in sorted(self.by_mutation.items())},
            "noisy": self.noisy,
            "seconds": {
                "median": float(np.median(s)),
                "p99": float(np.quantile(s, 0.99)),
                "max": float(s.max()),
            },
            "findings": self.findings,
            "noisy_examples": self.noisy_examples,
        }


def fuzz_group(
    group: str,
    seeds: list[Path],
    n: int,
    *,
    seed: int,
    run: Runner,
    save: Path | None = None,
    progress: Callable[[GroupResult], None] | None = None,
    every: int = 5000,
    mutator: Mutator | None = None,
    start: int = 0,
) -> GroupResult:
    """Read ``n`` mutations of ``seeds`` (inputs ``start`` to ``start + n``, in the order of
    :func:`schedule`) and count the outcomes; ``progress`` is called with the counts so far
    every ``every`` inputs."""
    res = GroupResult(group, [p.name for p in seeds])
    order = tuple(schedule(seeds))
    job = Job(group, tuple(os.fspath(p) for p in seeds), order, seed, start, start + n, mutator)
    blobs: list[bytes] | None = None
    for i, outcome, detail, seconds, noisy, desc in run.run(job):
        k = order[i % len(order)]
        res.n += 1
        res.outcomes[outcome] += 1
        res.by_mutation.setdefault(desc.split()[0], Counter())[outcome] += 1
        res.noisy += noisy
        res.seconds.append(seconds)
        if progress is not None and res.n % every == 0:
            progress(res)
        if noisy and len(res.noisy_examples) < 20:
            res.noisy_examples.append({"seed": seeds[k].name, "mutation": desc, "detail": detail})
        if outcome in BAD:
            if blobs is None:
                blobs = [p.read_bytes() for p in seeds]
            data, _, _ = make_input(job, blobs, i)
            digest = hashlib.sha256(data).hexdigest()[:12]
            entry = {"seed": seeds[k].name, "mutation": desc, "outcome": outcome, "input": i,
                     "detail": detail, "sha256": digest}  # fmt: skip
            if save is not None:
                save.mkdir(parents=True, exist_ok=True)
                name = f"{group}-{outcome}-{digest}{seeds[k].suffix}"
                (save / name).write_bytes(data)
                entry["file"] = name
            res.findings.append(entry)
    return res


def memory_folder() -> str | None:
    """``/dev/shm`` where it is a writable folder (a file system in memory), else the default.

    Each input is written, then opened by the reader: on a disk file system mounted with
    ``discard`` the rewrite of the input costs ~9 ms on a loaded machine, ten times the read.
    """
    shm = "/dev/shm"
    return shm if os.path.isdir(shm) and os.access(shm, os.W_OK | os.X_OK) else None


def campaign(
    per_format: int | dict[str, int],
    *,
    seed: int,
    corpus: Path | None,
    save: Path | None,
    groups: list[str],
    done: Callable[[dict[str, GroupResult]], None] | None = None,
    start: int = 0,
) -> dict[str, GroupResult]:
    """Fuzz each format group with ``per_format`` inputs (one count, or one per group); one
    rng per input (:func:`input_rng`); ``done`` is called with the results so far after each
    group and every 5000 inputs (the group in progress included)."""
    out: dict[str, GroupResult] = {}
    counts = per_format if isinstance(per_format, dict) else dict.fromkeys(groups, per_format)
    with tempfile.TemporaryDirectory(prefix="scaffscan-fuzz-", dir=memory_folder()) as tmp:
        work = Path(tmp)
        seeds = seed_files(corpus, work / "seeds")
        with runner(work) as run:
            for g in groups:

                def progress(res: GroupResult, g: str = g) -> None:
                    print(f"  {g}: {res.n} of {counts[g]}, {dict(res.outcomes)}",
                          file=sys.stderr, flush=True)  # fmt: skip
                    if done is not None:
                        done({**out, g: res})

                out[g] = fuzz_group(g, seeds[g], counts[g], seed=seed, run=run, save=save,
                                    progress=progress if done is not None else None,
                                    start=start)  # fmt: skip
                if done is not None:
                    done(out)
    return out


def _markdown(
    groups: dict[str, dict[str, Any]],
    meta: dict[str, Any],
    commands: list[str],
    state: dict[str, Any],
) -> str:
    """The report of ``groups`` (each a :meth:`GroupResult.summary`)."""
    import datetime

    from _provenance import machine

    about = (
        "Mutated real files (the shared corpus) and scaffscan's own files, read by "
        "`read_cloud` in a worker process under a per-input timeout of "
        f"{meta['timeout_s']:g} s and a memory limit. `bad` = contract + crash + hang + memory; "
        "the target is 0. See the module docstring of benchmarks/bench_fuzz.py for the classes."
    )
    commit = (state["commit"] or "unknown")[:12]
    if state["uncommitted"]:
        commit += f" with uncommitted changes to {', '.join(state['uncommitted'])}"
    run = "; ".join(f"`{c}`" for c in commands)
    lines = [  # _provenance.report_header, with the source state taken when the run began
        f"# Reader fuzzing\n\n{about}\n\n- command: {run}\n- machine: {machine()}\n"
        f"- date: {datetime.date.today().isoformat()}\n"
        f"- commit: {commit} (source digest {state['digest']})\n"
        f"- load average (1 min) at the start {meta['load_start']:.2f}, at the last write "
        f"{meta['load_now']:.2f}; wall {meta['wall_s']:.0f} s\n"
    ]
    by_source = meta.get("sources", {})
    if len({d for v in by_source.values() for d in v}) > 1:
        lines.append("Formats run in parts on different sources (digests): " + "; ".join(
            f"{g} {', '.join(v)}" for g, v in by_source.items()) + ".\n")  # fmt: skip
    if not meta.get("complete", True):
        lines.append("**Partial: the run was stopped or is still going; inputs read so far.**\n")
    lines.append("| format | inputs | ok | refused | contract | crash | hang | memory | noisy "
                 "| median s | max s |")  # fmt: skip
    lines.append("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for g, s in groups.items():
        o = s["outcomes"]
        n = s["inputs"]
        cells = [o.get(k, 0) for k in ("ok", "refused", "contract", "crash", "hang", "memory")]
        want = meta["counts"].get(g, n)
        lines.append(
            f"| {g} | {n}{'' if n == want else f' of {want}'} | "
            + " | ".join(str(c) for c in cells)
            + f" | {s['noisy']} | {s['seconds']['median']:.4f} | {s['seconds']['max']:.2f} |"
        )
    lines.append("")
    lines.append("Seeds per format: " + "; ".join(
        f"{g}: {len(s['seeds'])}" for g, s in groups.items()) + ".")  # fmt: skip
    for g, s in groups.items():
        for label, r in s.get("recheck", {}).items():
            rows = r["inputs"]
            sec = [x["seconds"] for x in rows]
            kinds = Counter(x["outcome"] for x in rows)
            lines.append(
                f"\n{g}: the {len(rows)} inputs past {meta['timeout_s']:g} s re-read one at a "
                f"time with a {meta.get('recheck_s', RECHECK_S):g} s bound ({label}, source "
                f"digest {r['source']['digest']}, load {r['load']:.1f}): "
                + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))
                + f"; {min(sec):.2f} to {max(sec):.2f} s."
            )
    found = [f for s in groups.values() for f in s["findings"]]
    lines.append("")
    if found:
        lines.append("## Findings\n")
        for f in found[:50]:
            lines.append(f"- {f['outcome']}: {f['seed']}, {f['mutation']}: {f['detail']}")
    else:
        lines.append("No crash, hang, memory blow-up or contract break was found.")
    return "\n".join(lines) + "\n"


def _join(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """One format's summary from runs over disjoint input ranges (``--start``): counts add up;
    the median and p99 are the largest of the parts' (an upper bound), the max the max."""
    if len(parts) == 1:
        return parts[0]
    out = {**parts[0], "inputs": sum(p["inputs"] for p in parts), "noisy": 0,
           "findings": [], "noisy_examples": []}  # fmt: skip
    outcomes: Counter[str] = Counter()
    by_mutation: dict[str, Counter[str]] = {}
    for p in parts:
        outcomes.update(p["outcomes"])
        for k, v in p["by_mutation"].items():
            by_mutation.setdefault(k, Counter()).update(v)
        out["noisy"] += p["noisy"]
        out["findings"] += p["findings"]
        out["noisy_examples"] += p["noisy_examples"]
    out["outcomes"] = dict(outcomes)
    out["by_mutation"] = {k: dict(v) for k, v in sorted(by_mutation.items())}
    out["seconds"] = {q: max(p["seconds"][q] for p in parts) for q in ("median", "p99", "max")}
    out["noisy_examples"] = out["noisy_examples"][:20]
    return out


def merge(stems: list[str]) -> dict[str, Any]:
    """Join the results of runs written with ``--out`` (run side by side) into
    ``bench_fuzz.json`` and ``bench_fuzz.md``: a format run in parts over disjoint input
    ranges (``--start``) is summed; two runs of the same range of a format keep the later."""
    sys.path.insert(0, str(HERE))
    from _provenance import json_default

    docs = [json.loads((RESULTS / f"{s}.json").read_text()) for s in stems]
    parts: dict[str, dict[int, dict[str, Any]]] = {}
    ranges: dict[str, list[tuple[int, int]]] = {}
    sources: dict[str, dict[int, str]] = {}
    for d in docs:
        first = int(d["meta"].get("start", 0))
        for g, summary in d["groups"].items():
            parts.setdefault(g, {})[first] = summary
            sources.setdefault(g, {})[first] = d["source"]["digest"]
    for g, by_start in parts.items():
        ranges[g] = sorted((a, a + s["inputs"]) for a, s in by_start.items())
        for (_, hi), (lo, _) in zip(ranges[g], ranges[g][1:], strict=False):
            if lo < hi:
                raise SystemExit(f"bench_fuzz: runs of {g} overlap ({ranges[g]})")
    groups = {g: _join([by_start[a] for a in sorted(by_start)]) for g, by_start in parts.items()}
    counts = dict.fromkeys(groups, 100_000)
    for d in docs:  # the target of a format is the count asked of the run that starts at 0
        if int(d["meta"].get("start", 0)) == 0:
            counts.update({g: n for g, n in d["meta"]["counts"].items() if g in d["groups"]})
    metas = [d["meta"] for d in docs]
    done = {g: s["inputs"] for g, s in groups.items()}
    counts = {g: max(counts[g], done[g]) for g in groups}
    digests = {g: sorted(set(v.values())) for g, v in sources.items()}
    meta = {**metas[0], "counts": counts, "done": done, "parts": stems, "ranges": ranges,
            "sources": digests,
            "load_start": max(m["load_start"] for m in metas),
            "load_now": max(m["load_now"] for m in metas),
            "wall_s": max(m["wall_s"] for m in metas),
            "complete": all(done[g] >= counts[g] for g in groups)}  # fmt: skip
    commands = [d["command"] for d in docs]
    doc = {"meta": meta, "source": docs[0]["source"], "command": commands, "groups": groups}
    text = json.dumps(doc, indent=2, default=json_default) + "\n"
    (RESULTS / "bench_fuzz.json").write_text(text)
    (RESULTS / "bench_fuzz.md").write_text(_markdown(groups, meta, commands, docs[0]["source"]))
    return doc


RECHECK_S = 120.0
"""The bound of a re-read of an input that ran past :data:`TIMEOUT_S` in the campaign."""


def recheck(label: str) -> dict[str, Any]:
    """Re-read, one at a time with a :data:`RECHECK_S` bound, every input of
    ``bench_fuzz.json`` that ran past the timeout, with the code importable now; record the
    outcomes under ``label`` and rewrite the report. A hang of a loaded machine (a LASzip child
    Python that took over 10 s to start) finishes; a true hang does not."""
    sys.path.insert(0, str(HERE))
    import scaffscan
    from _provenance import digest, json_default

    doc = json.loads((RESULTS / "bench_fuzz.json").read_text())
    root = Path(scaffscan.__file__).resolve().parent  # the code that reads: PYTHONPATH's
    state = {"digest": digest(root), "path": os.fspath(root)}
    with tempfile.TemporaryDirectory(prefix="scaffscan-fuzz-", dir=memory_folder()) as tmp:
        work = Path(tmp)
        with runner(work, timeout_s=RECHECK_S) as run:
            for s in doc["groups"].values():
                rows = []
                for f in s["findings"]:
                    if f["outcome"] != "hang" or "file" not in f:
                        continue
                    target = work / f"input{Path(f['file']).suffix}"
                    target.write_bytes((FINDINGS / f["file"]).read_bytes())
                    outcome, detail, seconds, _ = run.read(target)
                    rows.append({"file": f["file"], "outcome": outcome, "seconds": seconds,
                                 "detail": detail[:200]})  # fmt: skip
                if rows:
                    s.setdefault("recheck", {})[label] = {
                        "source": state,
                        "load": os.getloadavg()[0],
                        "inputs": rows,
                    }
    doc["meta"]["recheck_s"] = RECHECK_S
    text = json.dumps(doc, indent=2, default=json_default) + "\n"
    (RESULTS / "bench_fuzz.json").write_text(text)
    commands = doc["command"] if isinstance(doc["command"], list) else [doc["command"]]
    (RESULTS / "bench_fuzz.md").write_text(
        _markdown(doc["groups"], doc["meta"], commands, doc["source"])
    )
    return doc


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-format", type=int, default=100_000)
    ap.add_argument("--counts", default="", help="per-group counts, e.g. las=5000,ply=100000")
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--quick", action="store_true", help="200 inputs per format")
    ap.add_argument("--formats", default=",".join(GROUPS), help="comma-separated groups")
    ap.add_argument("--out", default="bench_fuzz", help="results file stem (a run of a part)")
    ap.add_argument("--start", type=int, default=0, help="index of the first input (a part)")
    ap.add_argument("--merge", default="", help="comma-separated --out stems to join")
    ap.add_argument("--recheck", default="", help="re-read the hangs of bench_fuzz.json: label")
    args = ap.parse_args(argv)
    if args.recheck:
        doc = recheck(args.recheck)
        for g, s in doc["groups"].items():
            for label, r in s.get("recheck", {}).items():
                print(f"bench_fuzz recheck {g} ({label}): "
                      + str(Counter(x["outcome"] for x in r["inputs"])))  # fmt: skip
        return
    if args.merge:
        doc = merge([s for s in args.merge.split(",") if s])
        bad = {g: sum(s["outcomes"].get(k, 0) for k in BAD) for g, s in doc["groups"].items()}
        print("bench_fuzz: " + ", ".join(f"{g} {s['inputs']} read, {bad[g]} bad"
                                         for g, s in doc["groups"].items()))  # fmt: skip
        return
    sys.path.insert(0, str(HERE))
    from _provenance import command_line, json_default, src_state

    groups = [g for g in args.formats.split(",") if g]
    counts = dict.fromkeys(groups, 200 if args.quick else args.per_format)
    for item in filter(None, args.counts.split(",")):
        g, _, k = item.partition("=")
        counts[g] = int(k)
    command = command_line("bench_fuzz.py", sys.argv[1:] if argv is None else argv)
    state = src_state()  # the code the workers run: taken before the first fork
    t0 = time.perf_counter()
    load_start = os.getloadavg()[0]

    def write(results: dict[str, GroupResult]) -> None:
        meta = {"counts": counts, "seed": args.seed, "timeout_s": TIMEOUT_S, "start": args.start,
                "load_start": load_start, "load_now": os.getloadavg()[0],
                "memory_limit_bytes": MEMORY_BYTES, "wall_s": time.perf_counter() - t0,
                "corpus": os.fspath(CORPUS) if CORPUS.is_dir() else None,
                "complete": all(g in results and results[g].n == counts[g] for g in groups),
                "done": {g: r.n for g, r in results.items()}}  # fmt: skip
        summaries = {g: r.summary() for g, r in results.items()}
        doc = {"meta": meta, "source": state, "command": command, "groups": summaries}
        RESULTS.mkdir(parents=True, exist_ok=True)
        text = json.dumps(doc, indent=2, default=json_default) + "\n"
        (RESULTS / f"{args.out}.json").write_text(text)
        (RESULTS / f"{args.out}.md").write_text(_markdown(summaries, meta, [command], state))

    corpus = CORPUS if CORPUS.is_dir() else None
    results = campaign(counts, seed=args.seed, corpus=corpus, save=FINDINGS, groups=groups,
                       done=write, start=args.start)  # fmt: skip
    wall = time.perf_counter() - t0
    bad = {g: sum(r.outcomes[k] for k in BAD) for g, r in results.items()}
    total = sum(r.n for r in results.values())
    print(
        f"bench_fuzz: {total} inputs (seed {args.seed}) in {wall:.0f} s; "
        + ", ".join(f"{g} {results[g].n} read, {bad[g]} bad" for g in results)
        + "; target 0 bad of 100000 per format"
    )


if __name__ == "__main__":
    main()
