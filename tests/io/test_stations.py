"""read_stations: scanner positions from a text file, one-line errors naming the file."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.io import read_stations


def test_stations_are_read_with_commas_spaces_and_comments(tmp_path):
    p = tmp_path / "stations.txt"
    p.write_text("# x y z\n\n835010.5, 817008.25, 13.5\n835014 817008.25 13.5  # second\n")
    got = read_stations(p)
    assert got.shape == (2, 3)
    np.testing.assert_allclose(got[0], [835010.5, 817008.25, 13.5])
    np.testing.assert_allclose(got[1], [835014.0, 817008.25, 13.5])


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("1 2 3\n4 5\n", "line 2 is not three numbers"),
        ("1 2 three\n", "line 1 is not three numbers"),
        ("1 2 nan\n", "line 1 is not three numbers"),
        ("# nothing\n", "holds no station"),
    ],
)
def test_bad_stations_files_name_the_file_and_line(tmp_path, text, needle):
    p = tmp_path / "st.txt"
    p.write_text(text)
    with pytest.raises(InvalidInputError) as exc:
        read_stations(p)
    msg = str(exc.value)
    assert "st.txt" in msg
    assert needle in msg
    assert "\n" not in msg


def test_a_missing_or_binary_stations_file_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match=r"nope\.txt"):
        read_stations(tmp_path / "nope.txt")
    bad = tmp_path / "bin.txt"
    bad.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(InvalidInputError, match="not a UTF-8"):
        read_stations(bad)
    with pytest.raises(InvalidInputError, match="is a folder"):
        read_stations(tmp_path)


def test_written_stations_read_back_to_a_tenth_of_a_millimetre(tmp_path):
    from scaffscan.io import write_stations

    heads = np.array([[835010.51234, 817008.25, 13.5], [-3.08, 8.25, 1.5]])
    path = write_stations(heads, tmp_path / "site.stations.txt")
    np.testing.assert_allclose(read_stations(path), heads, atol=5e-5)
    assert not list(tmp_path.glob(".*tmp*"))  # written in place, no temporary left
    with pytest.raises(InvalidInputError, match="stations"):
        write_stations([[1.0, 2.0]], tmp_path / "bad.txt")
    assert not (tmp_path / "bad.txt").exists()
