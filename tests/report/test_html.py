"""report.html without a browser: one offline file, text escaped, findings sorted by severity,
the verdict, the plan, the counts and the compliance table; bad targets refused."""

import base64
import json
import re
from html.parser import HTMLParser

import numpy as np
import pytest

from scaffscan.errors import InvalidInputError
from scaffscan.report import render_html, write_html


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.scripts, self.attrs, self._in_script = [], [], [], False

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attrs.append((tag, dict(attrs)))
        self._in_script = tag == "script"

    def handle_endtag(self, tag):
        self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts.append(data)


@pytest.fixture(scope="module")
def page(scene):
    return render_html(scene.report, cloud=scene.cloud, max_points=5000, rng=1)


def test_the_page_needs_no_network(page):
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert "https://" not in page.split("<script>")[0]  # no external stylesheet or script
    p = _Collect()
    p.feed(page)
    assert [a for t, a in p.attrs if t == "script" and "src" in a] == []
    assert any("OrbitControls" in s or "THREE" in s for s in p.scripts)


HOSTILE = "<script>alert('x')</script>&<b>"  # as tests/conftest.py laces the scene's texts


def test_text_from_input_files_is_escaped(page):
    # the hostile strings (path, message, clause, note, design name, pack name) appear escaped
    # and never as live markup
    assert HOSTILE not in page
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;&amp;&lt;b&gt;" in page
    p = _Collect()
    p.feed(page)
    assert p.tags.count("b") == 0


def test_the_verdict_and_its_counts(page, scene):
    m = re.search(r'id="verdict" data-verdict="(\w+)"', page)
    assert m
    assert m.group(1) == "unsafe"
    n = len(scene.report.model.bays)
    assert f"{n} bays: 1 judged (0 safe,\n1 unsafe), {n - 1} not observed" in page


def test_findings_are_sorted_by_severity_with_clause_measured_and_limit(page):
    table = page.split('<table id="findings">')[1].split("</table>")[0]
    rows = re.findall(r"<tr data-place=\"(\d+)\"><td class=\"sev-(\w+)\"", table)
    assert [s for _, s in rows] == ["critical", "major"]  # the critical one is listed first
    assert [int(i) for i, _ in rows] == [1, 0]  # each row points at its own place
    assert "0.82 m" in table
    assert "0.95 m" in table
    assert "EN 12811-1" in table


def test_plan_counts_and_compliance(page, scene):
    svg = page.split("<svg")[1].split("</svg>")[0]
    assert svg.count("<polygon") == len(scene.report.model.bays)
    for kind, n in scene.report.model.counts().items():
        assert f"<tr><td>{kind}</td><td class='n'>{n}</td></tr>" in page
    items = page.split("id='compliance-items'>")[1].split("</table>")[0]
    assert "G9" in items
    assert 'data-place="2"' in items
    assert "U1" not in items


def test_the_inlined_data_holds_the_model_and_the_cloud(page, scene):
    raw = page.split("id='scaffscan-data'>")[1].split("</script>")[0]
    doc = json.loads(raw)
    origin = np.array(doc["origin"])
    pos = np.frombuffer(base64.b64decode(doc["mesh"]["position"]), dtype=np.float32)
    pos = pos.reshape(-1, 3) + origin
    lo = np.min([c.shape.centre for c in scene.report.model.components], axis=0)
    hi = np.max([c.shape.centre for c in scene.report.model.components], axis=0)
    assert (pos.min(axis=0) < lo).all()
    assert (pos.max(axis=0) > hi).all()
    cloud = np.frombuffer(base64.b64decode(doc["cloud"]["position"]), dtype=np.float32)
    assert cloud.size == 5000 * 3
    assert doc["cloud"]["n_input"] == len(scene.cloud)
    assert len(doc["places"]) == 3
    loc = np.array(doc["places"][0]["location"]) + origin
    assert np.allclose(loc, scene.report.findings[0].location, atol=1e-6)


def test_write_html_refuses_a_folder_and_a_missing_folder(scene, tmp_path):
    with pytest.raises(InvalidInputError, match="is a folder"):
        write_html(scene.report, tmp_path)
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_html(scene.report, tmp_path / "nope" / "report.html")
    out = write_html(scene.report, tmp_path / "report.html", max_points=100)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]  # no temporary left
