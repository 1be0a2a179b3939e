"""The benchmark harness (benchmarks/bench_inspect.py) and its suite (benchmarks/sites.py)."""

from __future__ import annotations

import json

import pytest


@pytest.fixture(scope="module")
def bench(load_bench):
    return load_bench("bench_inspect")


@pytest.fixture(scope="module")
def tiny(bench):
    return bench.SiteSpec(
        name="tiny", scanner="tls", n_bays=2, n_lifts=1, resolution_deg=0.3, seed=1, quick=True
    )


def test_the_suite_covers_what_issue_3_asks(load_bench) -> None:
    sites = load_bench("sites")
    suite = sites.SITES
    names = [s.name for s in suite]
    assert len(set(names)) == len(names)
    normal = [s for s in suite if not s.big]
    assert len(normal) >= 12
    assert {s.scanner for s in normal} == {"tls", "slam"}
    noise = {s.noise if s.noise is not None else (0.002 if s.scanner == "tls" else 0.015)
             for s in normal}  # fmt: skip
    assert {0.002, 0.015} <= noise
    assert {1.0, 3.0} <= {s.tilt_deg for s in normal}
    assert {True, False} == {s.clutter for s in normal} == {s.stair for s in normal}
    assert any(s.offset[0] > 1e5 and s.yaw_deg not in (0, 90, 180, 270) for s in normal)
    assert min(s.n_bays for s in normal) == 2
    assert max(s.n_bays for s in normal) == 8
    assert {s.n_lifts for s in normal} == {1, 2, 3, 4}
    wanted = {
        "missing_platform",
        "tilted_platform",
        "oversized_bay",
        "missing_toe_board",
        "missing_guardrail",
        "missing_brace",
        "upright_out_of_plumb",
        "extra_stair_step",
    }
    assert wanted <= {d for s in normal for d in s.defects}
    (big,) = [s for s in suite if s.big]
    assert (big.scanner, big.n_bays, big.n_lifts) == ("tls", 6, 3)
    assert any(s.quick for s in suite)
    assert not big.quick
    assert sites.SiteSpec.from_dict(big.to_dict()) == big


def test_without_inspect_the_harness_says_so(bench, monkeypatch, tmp_path, capsys) -> None:
    import scaffscan.pipeline

    monkeypatch.delattr(scaffscan.pipeline, "inspect", raising=False)
    assert bench.main(["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "scaffscan.pipeline.inspect is not available" in err
    assert "--fake" in err
    assert not (tmp_path / "bench_inspect.json").exists()


def test_fake_run_recovers_what_the_fake_injected(bench, tiny, tmp_path, capsys) -> None:
    code = bench.main(["--fake", "--in-process", "--out", str(tmp_path)], sites=[tiny])
    assert code in (0, 1)
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("tiny ")
    assert lines[1].startswith("bench_inspect: 1 sites")
    doc = json.loads((tmp_path / "bench_inspect.json").read_text())
    ev = doc["evaluations"]["tiny"]
    # the fake moves every tube 3 mm off its axis and trims 1 cm off each end
    assert ev["errors"]["tube"]["position"]["mean"] == pytest.approx(0.003, abs=1e-6)
    assert ev["errors"]["tube"]["length"]["bias"] == pytest.approx(-0.02, abs=1e-6)
    # it adds one false ledger, and the stair has one tread too many
    assert ev["scores"]["tube"]["fp"] == 1
    assert ev["stairs"]["found"] == 1
    assert ev["stairs"]["steps_exact"] == 0
    # unobservable components are reported, and none of them is a false negative
    n_unseen = len(ev["observability"]["unobservable"])
    assert doc["pooled"]["tls"]["unobservable"] == n_unseen
    assert doc["pooled"]["tls"]["scores"]["upright"] == ev["scores"]["upright"]
    assert {t["target"] for t in doc["targets"]} >= {"tls F1 upright", "tls step count exact"}
    step = next(t for t in doc["targets"] if t["target"] == "tls step count exact")
    assert step["met"] is False
    md = (tmp_path / "bench_inspect.md").read_text()
    assert "| F1 uprights |" in md
    assert "step count exact" in md


def test_pooling_sums_counts_and_weights_errors(bench) -> None:
    from scaffscan.evaluate import evaluate
    from scaffscan.synth import generate_scaffold

    truth = generate_scaffold(n_bays=2, n_lifts=1, stair=False)
    a = evaluate(truth, truth).to_dict()
    b = evaluate(truth.with_components(truth.components[2:]), truth).to_dict()
    p = bench.pool([a, b])
    up = p["scores"]["upright"]
    assert (up["truth"], up["tp"], up["fn"]) == (12, 10, 2)
    assert up["recall"] == pytest.approx(10 / 12)
    n = a["errors"]["tube"]["position"]["n"] + b["errors"]["tube"]["position"]["n"]
    assert p["errors"]["tube"]["position"]["n"] == n
    assert p["errors"]["tube"]["position"]["mean"] == pytest.approx(0.0)
    assert p["stairs"]["sites_with_stairs"] == 0


@pytest.mark.slow
def test_a_site_runs_in_fresh_child_processes(bench, tiny) -> None:
    rec = bench.run_site(tiny, fake=True)
    assert rec["ok"], rec.get("error")
    assert rec["peak_rss_gb"] > 0.05
    assert rec["points"] > 1000
    assert rec["evaluation"]["scores"]["tube"]["tp"] > 0
