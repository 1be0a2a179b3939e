"""``scaffscan bev``, ``watch`` and ``patrol`` end to end, as a user runs them."""

from __future__ import annotations

import json
import threading
import time
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
import trimesh

from scaffscan.cloud import PointCloud
from scaffscan.io import read_report, write_cloud
from scaffscan.synth import build_site, generate_scaffold, inject_defect


def _sampled(rng: int, *, n_bays: int = 2, defects=("missing_platform",)):
    """Points sampled on a simulated site's surfaces near the scaffold (500 a square metre,
    1 cm noise) and its truth model."""
    gen = np.random.default_rng(rng)
    model = generate_scaffold(n_bays=n_bays, n_lifts=2, rng=gen)
    for d in defects:
        model = inject_defect(model, d, rng=gen)
    site = build_site(model, clutter=True, people=True, rng=gen)
    mesh = trimesh.Trimesh(site.mesh.vertices, site.mesh.faces, process=False)
    corners = np.vstack([b.corners for b in model.bays])[:, :2]
    c = mesh.triangles_center[:, :2]
    keep = np.flatnonzero(((c > corners.min(0) - 2) & (c < corners.max(0) + 2)).all(axis=1))
    sub = mesh.submesh([keep], append=True)
    pts, _ = trimesh.sample.sample_surface(sub, int(sub.area * 500), seed=rng)
    return np.asarray(pts) + gen.normal(0, 0.01, pts.shape), site.model


@pytest.fixture(scope="module")
def sampled_scan(tmp_path_factory):
    xyz, truth = _sampled(51)
    path = tmp_path_factory.mktemp("bev") / "map.ply"
    write_cloud(PointCloud(xyz), path)
    return path, xyz, truth


def _truth_status(truth):
    bad = {d["bay"] for d in truth.metadata["defects"] if d["defect"] == "missing_platform"}
    return {b.id: "unsafe" if b.id in bad else "safe" for b in truth.bays}


def test_bev_writes_units_and_the_image(run_cli, sampled_scan, tmp_path):
    path, _, truth = sampled_scan
    code, text = run_cli(["bev", str(path), "--out", str(tmp_path), "--no-inspect"])
    assert code == 0, text
    doc = json.loads((tmp_path / "units.json").read_text())
    assert doc["schema"] == "scaffscan.bev/1"
    units = doc["units"]
    assert len(units) == len(truth.bays)
    for u in units:
        assert {"id", "x", "y", "status", "bay", "score", "reason", "inspection_status"} <= set(u)
    want = _truth_status(truth)
    for b in truth.bays:  # each truth bay has its unit, at its centre, with its verdict
        d = [np.hypot(u["x"] - b.centre[0], u["y"] - b.centre[1]) for u in units]
        assert min(d) < 0.1
        assert units[int(np.argmin(d))]["status"] == want[b.id]
    import cv2

    img = cv2.imread(str(tmp_path / "bev.png"))
    assert img.shape[:2] == tuple(doc["grid"]["shape"])
    assert not list(tmp_path.glob(".*"))


@pytest.mark.slow
def test_bev_with_inspection_carries_its_verdicts_in_the_input_frame(run_cli, synth_site, tmp_path):
    code, text = run_cli(["bev", str(synth_site), "--out", str(tmp_path)])
    assert code == 0, text
    doc = json.loads((tmp_path / "units.json").read_text())
    assert doc["inspected"] is True
    truth = read_report(synth_site.with_name("site.truth.json")).model
    units = doc["units"]
    assert len(units) == len(truth.bays)
    for b in truth.bays:  # site-grid coordinates, yaw 20, tilt 1: x, y in the input frame
        d = [np.hypot(u["x"] - b.centre[0], u["y"] - b.centre[1]) for u in units]
        assert min(d) < 0.15
    assert all(u["inspection_status"] in ("safe", "unsafe", "not_observed") for u in units)
    assert all(u["status"] != "safe" or u["lifts"] for u in units)
    assert isinstance(doc["disagreements"], list)


def test_bev_bad_input_is_one_line_and_writes_nothing(run_cli, error_line, capsys, tmp_path):
    out = tmp_path / "out"
    code, _ = run_cli(["bev", str(tmp_path / "missing.ply"), "--out", str(out)])
    assert code == 2
    assert "missing.ply" in error_line(capsys)
    assert not out.exists()
    afile = tmp_path / "afile"
    afile.write_text("x")
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 10\nproperty float x\nend_header\n1\n")
    code, _ = run_cli(["bev", str(bad), "--out", str(out)])
    assert code == 2
    assert "bad.ply" in error_line(capsys)
    assert not out.exists()


def test_bev_units_carry_both_stages_and_no_classifier_leaves_the_geometric_ones(
    run_cli, sampled_scan, tmp_path
):
    path, _, _ = sampled_scan
    code, text = run_cli(["bev", str(path), "--out", str(tmp_path / "a"), "--no-inspect"])
    assert code == 0, text
    doc = json.loads((tmp_path / "a" / "units.json").read_text())
    assert doc["classified"] is True
    assert isinstance(doc["classifier_disagreements"], list)
    for u in doc["units"]:
        assert u["geometric_status"] in {"safe", "unsafe", "not_observed"}
        assert u["classifier"]["status"] in {"safe", "unsafe", "not_observed"}
        assert len(u["classifier"]["lifts"]) == len(u["lifts"])
        if u["geometric_status"] != "safe":  # never made safer
            assert u["status"] != "safe"
    code, text = run_cli(
        ["bev", str(path), "--out", str(tmp_path / "b"), "--no-inspect", "--no-classifier"]
    )
    assert code == 0, text
    geo = json.loads((tmp_path / "b" / "units.json").read_text())
    assert geo["classified"] is False
    assert all(u["classifier"] is None for u in geo["units"])
    assert [u["status"] for u in geo["units"]] == [u["geometric_status"] for u in doc["units"]]


def test_train_bev_refuses_an_output_that_is_not_onnx_in_one_line(
    run_cli, error_line, capsys, tmp_path
):
    pytest.importorskip("torch")  # the train extra
    code, _ = run_cli(["train-bev", "--out", str(tmp_path / "net.pt"), "--sites", "1"])
    assert code == 2
    assert "net.pt" in error_line(capsys)
    assert not list(tmp_path.iterdir())


@pytest.mark.slow
def test_train_bev_writes_a_network_bev_can_load(run_cli, tmp_path):
    pytest.importorskip("torch")  # the train extra
    from scaffscan.bev import CROP_SHAPE, LIFT_CLASSES, N_CHANNELS, UnitClassifier

    out = tmp_path / "net.onnx"
    args = ["--sites", "2", "--epochs", "2", "--steps", "2", "--surface-only", "--seed", "5"]
    code, text = run_cli(["train-bev", *args, "--out", str(out)])
    assert code == 0, text
    assert "wrote" in text
    probs = UnitClassifier(out).predict(np.zeros((3, N_CHANNELS, *CROP_SHAPE), np.float32))
    assert probs.shape == (3, len(LIFT_CLASSES))


def _feed(folder: Path, xyz: np.ndarray, steps: int, pause: float) -> None:
    """A mapper: snapshots of a growing map written under a dot name, then renamed; one
    half-written snapshot left under a plain name first."""
    (folder / "map_0000.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vert")
    for k in range(1, steps + 1):
        part = PointCloud(xyz[: len(xyz) * k // steps])
        tmp = folder / f".map_{k:04d}.ply"
        write_cloud(part, tmp.with_name(f"tmp_{k:04d}.ply"))
        tmp.with_name(f"tmp_{k:04d}.ply").rename(tmp)
        time.sleep(pause)
        tmp.rename(folder / f"map_{k:04d}.ply")
        time.sleep(pause)


def test_watch_follows_a_snapshot_folder(run_cli, capsys, sampled_scan, tmp_path):
    _, xyz, truth = sampled_scan
    src, out = tmp_path / "snaps", tmp_path / "out"
    src.mkdir()
    feeder = threading.Thread(target=_feed, args=(src, xyz, 3, 0.3))
    feeder.start()
    code, text = run_cli(
        ["watch", str(src), "--out", str(out), "--timeout", "3", "--interval", "0.2"]
    )
    feeder.join()
    assert code == 0
    lines = [json.loads(ln) for ln in text.splitlines()]
    assert lines
    assert all({"t", "n_points", "units"} <= set(d) for d in lines)
    assert lines[-1]["n_points"] == len(xyz)
    assert [d["n_points"] for d in lines] == sorted(d["n_points"] for d in lines)
    assert all(d["n_new"] < len(xyz) for d in lines[1:])  # only the new points each time
    final = {u["status"] for u in lines[-1]["units"]}
    assert final == set(_truth_status(truth).values())
    assert "map_0000.ply" in capsys.readouterr().err  # the half-written one, skipped
    assert json.loads((out / "units.json").read_text())["n_points"] == len(xyz)
    assert (out / "bev.png").is_file()


def test_watch_an_empty_folder_says_so_then_exits_2(run_cli, capsys, tmp_path):
    code, _ = run_cli(["watch", str(tmp_path), "--out", str(tmp_path / "o"), "--timeout", "0.5"])
    assert code == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert any("waiting" in ln for ln in err)
    assert err[-1].startswith("scaffscan: error: ")
    assert "no readable map snapshot" in err[-1]


def _bag(path: Path, clouds, *, msgtype="sensor_msgs/msg/PointCloud2"):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    with Writer(path, version=9) as w:
        conn = w.add_connection(
            "/cloud_registered" if clouds else "/chatter", msgtype, typestore=ts
        )
        if not clouds:
            w.write(conn, 1, ts.serialize_cdr(T[msgtype](data="hi"), msgtype))
            return
        fields = [
            T["sensor_msgs/msg/PointField"](name=n, offset=4 * i, datatype=7, count=1)
            for i, n in enumerate("xyz")
        ]
        for t, xyz in clouds:
            stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(t % 1 * 1e9))
            msg = T["sensor_msgs/msg/PointCloud2"](
                header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="map"),
                height=1, width=len(xyz), fields=fields, is_bigendian=False, point_step=12,
                row_step=12 * len(xyz), data=np.frombuffer(xyz.astype("<f4").tobytes(), np.uint8),
                is_dense=True,
            )  # fmt: skip
            w.write(conn, int(t * 1e9), ts.serialize_cdr(msg, msgtype))


def test_watch_a_bag_once_a_second_of_bag_time(run_cli, sampled_scan, tmp_path):
    _, xyz, truth = sampled_scan
    parts = np.array_split(xyz[np.random.default_rng(52).permutation(len(xyz))], 12)
    _bag(tmp_path / "run", [(0.25 * i, p) for i, p in enumerate(parts)])  # 3 s of scans
    code, text = run_cli(["watch", str(tmp_path / "run"), "--out", str(tmp_path / "out")])
    assert code == 0
    lines = [json.loads(ln) for ln in text.splitlines()]
    assert 3 <= len(lines) <= 5  # t = 0, 1, 2 and the rest at the end
    assert np.all(np.diff([d["t"] for d in lines]) >= 0.7)
    assert lines[-1]["n_points"] == len(xyz)
    assert {u["status"] for u in lines[-1]["units"]} == set(_truth_status(truth).values())


def test_watch_a_bag_without_pointcloud2_exits_2(run_cli, error_line, capsys, tmp_path):
    _bag(tmp_path / "chat", [], msgtype="std_msgs/msg/String")
    code, _ = run_cli(["watch", str(tmp_path / "chat"), "--out", str(tmp_path / "o")])
    assert code == 2
    assert "no sensor_msgs/PointCloud2" in error_line(capsys)


def test_patrol_record_then_replay(run_cli, capsys, tmp_path):
    t = np.arange(0, 40, 0.1)
    xy = np.column_stack([0.5 * t, np.zeros_like(t)])
    traj = tmp_path / "walk.csv"
    traj.write_text(
        "t,x,y,z\n"
        + "".join(f"{a:.2f},{x:.3f},{y:.3f},0\n" for a, (x, y) in zip(t, xy, strict=True))
    )
    route = tmp_path / "route.csv"
    code, _ = run_cli(["patrol", "record", str(traj), "--out", str(route), "--every", "4"])
    assert code == 0
    assert len(route.read_text().splitlines()) == 1 + 11  # t = 0, 4, ..., 36 and the last pose
    code, text = run_cli(["patrol", "replay", str(route), str(traj)])
    assert code == 0
    goals = [json.loads(ln)["goal_index"] for ln in text.splitlines()]
    assert goals == sorted(goals)
    assert goals[-1] == 11
    assert "11 of 11 waypoints reached" in capsys.readouterr().err


def test_watch_a_bag_of_whole_maps_folds_in_only_the_new_points(run_cli, sampled_scan, tmp_path):
    _, xyz, _ = sampled_scan
    xyz = xyz[np.random.default_rng(53).permutation(len(xyz))]
    maps = [(float(i), xyz[: len(xyz) * i // 4]) for i in range(1, 5)]  # the map so far, 1 Hz
    _bag(tmp_path / "maps", maps)
    argv = ["watch", str(tmp_path / "maps"), "--out", str(tmp_path / "o"), "--bag-messages", "maps"]
    code, text = run_cli(argv)
    assert code == 0
    lines = [json.loads(ln) for ln in text.splitlines()]
    assert [d["n_points"] for d in lines] == [len(m) for _, m in maps]
    assert [d["n_new"] for d in lines] == [len(maps[0][1])] + [
        len(b) - len(a) for (_, a), (_, b) in pairwise(maps)
    ]
