"""report.html in a real browser: it renders with no console error, the 3D canvas shows the
model in the status colours, and a click on a finding flies the camera to its place."""

import numpy as np
import pytest

from scaffscan.report import write_html

_GREEN = np.array([46, 158, 69])  # ok components (the viewer's colour, lit)


def _colour_share(png: bytes, rgb: np.ndarray, tol: int = 60) -> float:
    import cv2

    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1].astype(int)
    near = np.abs(img - rgb).max(axis=2) < tol
    return float(near.mean())


@pytest.mark.slow
def test_the_report_renders_and_a_click_flies_to_the_finding(scene, browser, tmp_path, artefacts):
    path = write_html(scene.report, tmp_path / "report.html", cloud=scene.cloud, max_points=20000)
    page = browser.new_page(viewport={"width": 1100, "height": 800})
    problems: list[str] = []
    page.on(
        "console", lambda m: problems.append(m.text) if m.type in ("error", "warning") else None
    )
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.goto(path.as_uri())
    page.wait_for_function("window.scaffscanView && window.scaffscanView.ready", timeout=60_000)
    assert page.evaluate("window.scaffscanView.webgl") is not False, "no WebGL in the browser"
    view = page.locator("#view canvas")
    view.scroll_into_view_if_needed()
    shot = view.screenshot(path=str(artefacts / "report_view.png"))
    # not blank: the model's ok colour covers part of the canvas, and the canvas is not uniform
    assert _colour_share(shot, _GREEN) > 0.002
    import cv2

    img = cv2.imdecode(np.frombuffer(shot, np.uint8), cv2.IMREAD_GRAYSCALE)
    assert img.std() > 5

    before = np.array(page.evaluate("window.scaffscanView.camera()"))
    row = page.locator("#findings tr[data-place]").first  # the critical finding: place 1
    row.click()
    page.wait_for_function("window.scaffscanView.flights > 0 && !window.scaffscanView.flying")
    after = np.array(page.evaluate("window.scaffscanView.camera()"))
    origin = np.array(
        page.evaluate("JSON.parse(document.getElementById('scaffscan-data').textContent).origin")
    )
    target = scene.report.findings[1].location - origin
    # the orbit target is the finding's place, the camera came close to it
    assert np.allclose(after[3:], target, atol=1e-3)
    assert np.linalg.norm(after[:3] - target) < np.linalg.norm(before[:3] - target)
    assert np.linalg.norm(after[:3] - target) <= 4.0 + 1e-3
    page.screenshot(path=str(artefacts / "report_page.png"), full_page=True)
    assert problems == []
    page.close()
