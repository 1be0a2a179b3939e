"""Live sources: PointCloud2 payloads decoded from their own layout, snapshots that are still
being written left alone, bags read back as they were written."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from scaffscan.bev import decode_pointcloud2, is_bag, latest_snapshot, read_bag_clouds
from scaffscan.errors import InvalidInputError

_KIND = {np.dtype("f4"): 7, np.dtype("f8"): 8}


def _payload(xyz, *, kind="f4", big=False, extra=True):
    """A PointCloud2 payload of ``xyz`` with x, y, z of ``kind``, an intensity field before
    them and padding after (if ``extra``), in the given byte order."""
    end = ">" if big else "<"
    names, fmts = (["intensity"] if extra else []) + ["x", "y", "z"], []
    fmts = ([end + "f4"] if extra else []) + [end + kind] * 3
    dt = np.dtype({"names": names, "formats": fmts})
    step = dt.itemsize + (6 if extra else 0)
    dt = np.dtype(
        {
            "names": names,
            "formats": fmts,
            "offsets": [dt.fields[n][1] for n in names],
            "itemsize": step,
        }
    )
    rec = np.zeros(len(xyz), dt)
    for i, n in enumerate("xyz"):
        rec[n] = xyz[:, i]
    fields = [
        SimpleNamespace(
            name=n,
            offset=dt.fields[n][1],
            datatype=_KIND[np.dtype(kind)] if n in "xyz" else 7,
            count=1,
        )
        for n in names
    ]
    return fields, rec.tobytes(), step


@pytest.mark.parametrize("kind", ["f4", "f8"])
@pytest.mark.parametrize("big", [False, True])
def test_payloads_of_any_layout_decode_to_their_points(kind, big):
    rng = np.random.default_rng(31)
    xyz = rng.uniform(-20, 20, (257, 3))
    fields, raw, step = _payload(xyz, kind=kind, big=big)
    got = decode_pointcloud2(fields, raw, point_step=step, n_points=len(xyz), is_bigendian=big)
    tol = 1e-5 * 20 if kind == "f4" else 0.0
    assert np.allclose(got, xyz, atol=tol)


def test_nan_points_are_dropped():
    xyz = np.array([[1.0, 2.0, 3.0], [np.nan, 0.0, 0.0], [4.0, 5.0, 6.0]])
    fields, raw, step = _payload(xyz, extra=False)
    assert decode_pointcloud2(fields, raw, point_step=step, n_points=3).shape == (2, 3)


def test_a_payload_without_z_or_truncated_is_refused():
    fields, raw, step = _payload(np.zeros((4, 3)))
    with pytest.raises(InvalidInputError, match="no z field"):
        decode_pointcloud2([f for f in fields if f.name != "z"], raw, point_step=step, n_points=4)
    with pytest.raises(InvalidInputError, match="truncated"):
        decode_pointcloud2(fields, raw[:-3], point_step=step, n_points=4)


def test_latest_snapshot_skips_files_still_being_written(tmp_path):
    assert latest_snapshot(tmp_path) is None
    (tmp_path / ".map_0002.ply").write_bytes(b"ply")  # being written
    (tmp_path / "notes.txt").write_text("x")
    assert latest_snapshot(tmp_path) is None
    first = tmp_path / "map_0001.pcd"
    first.write_bytes(b"x")
    assert latest_snapshot(tmp_path) == first
    assert is_bag(tmp_path / "run.mcap")
    assert not is_bag(first)


def _write_bag(path: Path, clouds, *, topic="/map", msgtype="sensor_msgs/msg/PointCloud2"):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    pc2, pf = ts.types["sensor_msgs/msg/PointCloud2"], ts.types["sensor_msgs/msg/PointField"]
    header, stamp = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    with Writer(path, version=9) as w:
        if msgtype != "sensor_msgs/msg/PointCloud2":
            conn = w.add_connection(topic, msgtype, typestore=ts)
            s = ts.types[msgtype](data="hello")
            w.write(conn, 1, ts.serialize_cdr(s, msgtype))
            return
        conn = w.add_connection(topic, msgtype, typestore=ts)
        for k, (t, xyz) in enumerate(clouds):
            fields, raw, step = _payload(xyz)
            msg = pc2(
                header=header(stamp=stamp(sec=int(t), nanosec=int((t % 1) * 1e9)), frame_id="map"),
                height=1,
                width=len(xyz),
                fields=[
                    pf(name=f.name, offset=f.offset, datatype=f.datatype, count=1) for f in fields
                ],
                is_bigendian=False,
                point_step=step,
                row_step=step * len(xyz),
                data=np.frombuffer(raw, np.uint8),
                is_dense=True,
            )
            w.write(conn, int(t * 1e9) + k, ts.serialize_cdr(msg, msgtype))


def test_a_bag_reads_back_its_clouds_in_time_order(tmp_path):
    rng = np.random.default_rng(32)
    clouds = [(0.5 * i, rng.uniform(-5, 5, (100 + i, 3))) for i in range(4)]
    _write_bag(tmp_path / "run", clouds)
    got = list(read_bag_clouds(tmp_path / "run"))
    assert [round(g.t, 3) for g in got] == [round(t, 3) for t, _ in clouds]
    for g, (_, xyz) in zip(got, clouds, strict=True):
        assert np.allclose(g.xyz, xyz, atol=1e-5)


def test_a_bag_without_pointcloud2_is_refused_naming_what_it_holds(tmp_path):
    _write_bag(tmp_path / "chat", [], topic="/chatter", msgtype="std_msgs/msg/String")
    with pytest.raises(InvalidInputError, match=r"no sensor_msgs/PointCloud2.*/chatter"):
        list(read_bag_clouds(tmp_path / "chat"))


def test_a_file_that_is_not_a_bag_is_refused(tmp_path):
    bad = tmp_path / "x.bag"
    bad.write_bytes(b"not a bag at all")
    with pytest.raises(InvalidInputError, match="not a readable ROS bag"):
        list(read_bag_clouds(bad))
