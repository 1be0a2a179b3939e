"""scan_survey: each station's scan in its scanner's frame, the true poses kept."""

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.synth import scan_survey, scan_tls, survey_stations
from scaffscan.synth._testscene import small_site


def test_scans_are_in_their_scanners_frames():
    site = small_site()
    s = scan_survey(site, n_stations=3, angular_resolution_deg=1.0, max_tilt_deg=0.01, rng=4)
    assert len(s.scans) == len(s.poses) == 3
    for scan, pose, head in zip(s.scans, s.poses, s.stations, strict=True):
        assert "station" not in scan
        np.testing.assert_allclose(pose.translation, head)
        # levelled to 0.01 deg: the frame's z axis is the site's within that
        tilt = np.degrees(np.arccos(np.clip(pose.rotation[2, 2], -1, 1)))
        assert tilt <= 0.01 + 1e-9
        # the scanner is at the origin: no return nearer than the scanner's least range
        assert np.linalg.norm(scan.xyz, axis=1).min() >= 0.6 - 0.01
        # moved by its pose, the scan lies where a scan of the site from there does
        ref = scan_tls(site, stations=head[None], angular_resolution_deg=1.0, range_noise=0.0)
        back = pose.apply(scan.xyz)
        assert abs(len(back) - len(ref)) <= 0.01 * len(ref)
        np.testing.assert_allclose(back.mean(axis=0), ref.xyz.mean(axis=0), atol=0.05)
    rel = s.relative_poses(1)
    np.testing.assert_allclose(rel[1].matrix, np.eye(4), atol=1e-12)


def test_survey_stations_and_bad_input():
    site = small_site()
    heads = survey_stations(site, 5, rng=1)
    assert heads.shape == (5, 3)
    assert len(np.unique(heads.round(3), axis=0)) == 5
    with pytest.raises(InvalidInputError, match="n_stations"):
        survey_stations(site, 0)
    with pytest.raises(InvalidInputError, match="max_tilt_deg"):
        scan_survey(site, n_stations=2, max_tilt_deg=-1.0)
