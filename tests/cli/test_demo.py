"""``kinecal demo``: the seed's simulation end to end."""

import json

import numpy as np
import pytest

import kinecal
from kinecal.cli._cli import main
from kinecal.cli._demo import SEED_RESULT, run_demo


@pytest.fixture(scope="module")
def default_demo(tmp_path_factory):
    """The demo as ``make demo`` runs it (defaults), output and folder."""
    import contextlib
    import io
    out = tmp_path_factory.mktemp("demo") / "demo-output"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["demo", "--out", str(out)])
    assert rc == 0
    return buf.getvalue(), out


def test_default_demo_meets_the_target(default_demo):
    text, out = default_demo
    s = json.loads((out / "summary.json").read_text())
    for key in ("before_mean_mm", "before_max_mm", "after_mean_mm", "after_max_mm", "seed", "noise_mm"):
        assert key in s
    assert s["noise_mm"] == 0.02 and s["poses"] == 200 and s["holdout"] == 100 and s["seed"] == 1
    # the target: at least 99.5% less held-out mean error with realistic noise
    assert 1 - s["after_mean_mm"] / s["before_mean_mm"] >= 0.995
    assert s["reduction_mean_pct"] == pytest.approx(100 * (1 - s["after_mean_mm"] / s["before_mean_mm"]))
    # the floor: measured points scatter by the noise (mean norm sigma sqrt(8/pi) = 0.032 mm)
    assert 0.02 < s["after_mean_mm"] < 0.05
    assert s["seed_paper"]["before_mean_mm"] == 45.5 and s["seed_paper"]["after_max_mm"] == 76.716
    assert s["provenance"]["seed"] == 1 and s["provenance"]["command"].startswith("kinecal demo")


def test_default_demo_prints_the_seeds_tables(default_demo):
    text, _ = default_demo
    for title in ("Reference DH (ur5-seed)", "Actual DH (ur5-seed-actual)", "Identified DH"):
        assert title in text
    for figure in SEED_RESULT.values():
        assert f"{figure:.6f}" in text
    assert "maximum error" in text and "average error" in text
    assert "seed 1" in text
    assert "held at identity" in text and "indistinguishable from" in text


def test_default_demo_files(default_demo):
    _, out = default_demo
    cal = kinecal.load_robot(out / "calibrated.yaml")
    assert cal.n_joints == 6
    html = (out / "report.html").read_text()
    assert "<html" in html.lower() and "data:image/" in html


def test_exact_case_recovers_the_actual_robot():
    demo = run_demo(poses=40, holdout=20, noise_mm=0.0, seed=4)
    assert demo.after.max() < 1e-9
    # every identified parameter that the actual table pins down is recovered
    act, cal = demo.actual, demo.result.robot
    for name in ("d1", "a2", "a3", "d4", "alpha1", "alpha4"):
        assert cal.param(name) == pytest.approx(act.param(name), abs=1e-9), name
    # alpha5 is held: with the flange point on joint 6's axis it cannot be told apart from d5
    assert "alpha5" in demo.result.unidentifiable
    assert cal.param("alpha5") == kinecal.load_robot("ur5-seed").param("alpha5")


def test_same_seed_same_demo():
    a = run_demo(poses=30, holdout=10, seed=8)
    b = run_demo(poses=30, holdout=10, seed=8)
    np.testing.assert_array_equal(a.after, b.after)
    c = run_demo(poses=30, holdout=10, seed=9)
    assert not np.array_equal(a.before, c.before)


def test_free_frames(tmp_path, capsys):
    rc = main(["demo", "--out", str(tmp_path / "d"), "--poses", "60", "--holdout", "30", "--seed", "2",
               "--free-frames"])
    out = capsys.readouterr().out
    assert rc == 0
    s = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert s["frames"] == "estimated" and "base.x" in s["identified"]
    assert s["unidentifiable"]["theta1"] == "indistinguishable from base.yaw"
    assert s["after_mean_mm"] < 0.1
    assert "--free-frames" in out


def test_demo_bad_input_writes_nothing(tmp_path, capsys):
    rc = main(["demo", "--out", str(tmp_path / "no" / "such" / "dir")])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error:") and len(err.strip().splitlines()) == 1
    rc = main(["demo", "--out", str(tmp_path / "d"), "--noise-mm", "-1"])
    assert rc == 2
    assert list(tmp_path.iterdir()) == []


def test_readme_quotes_the_default_demo(default_demo):
    from pathlib import Path
    _, out = default_demo
    s = json.loads((out / "summary.json").read_text())
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    quoted = (f"falls from {s['before_mean_mm']:.2f} mm to {s['after_mean_mm']:.3f} mm "
              f"({s['reduction_mean_pct']:.2f}%;")
    assert quoted in " ".join(readme.split())


def test_the_seeds_method_meets_the_target_too(tmp_path, capsys):
    rc = main(["demo", "--out", str(tmp_path / "gn"), "--method", "gauss-newton"])
    assert rc == 0 and "gauss-newton" in capsys.readouterr().out
    s = json.loads((tmp_path / "gn" / "summary.json").read_text())
    assert s["method"] == "gauss-newton"
    assert 1 - s["after_mean_mm"] / s["before_mean_mm"] >= 0.995
