"""Monte Carlo tests of the uncertainty figures, one per situation of issue 14
(docs/uncertainty.md): robust losses with gross outliers, cross-validation with outliers, a
joint that never moves, and few poses. Each runs at least 30 seeded replicates of
:func:`kinecal.calibration._trials.uncertainty_trial` and asserts bands that hold with margin for any
seed set (the benchmark's 200 replicates sit well inside them)."""

import json

import numpy as np
import pytest

import kinecal
from kinecal.cli._cli import main
from kinecal.calibration._trials import summarise_trials, uncertainty_trial

REPS = 30
SEEDS = range(5000, 5000 + REPS)


def trials(**options):
    return [uncertainty_trial(s, case="ur5", **options) for s in SEEDS]


@pytest.fixture(scope="module")
def clean():
    return trials()


@pytest.mark.parametrize("loss", ["huber", "soft_l1"])
def test_robust_losses_with_gross_outliers_give_honest_figures(clean, loss):
    """5 % of the rows 5 mm off: the standard errors, intervals and predicted workspace rms
    stay honest, and the model stays near the clean fit's accuracy."""
    clean_real = summarise_trials(clean)["real_mm"]
    t = trials(outliers=3, loss=loss)
    s = summarise_trials(t, clean_real)
    assert 0.6 <= s["z2"] <= 1.6, s
    assert 0.90 <= s["cover"] <= 0.99, s
    assert 0.8 <= s["pred_real"] <= 1.25, s
    assert s["real_clean"] <= 1.35, s  # the plain least-squares start was ~3x
    assert all(len(x["result"].outliers) >= 3 for x in t)  # the gross rows are flagged


def test_cross_validation_reports_the_rows_not_flagged():
    """With outliers dropped the model is good to the noise: the cross-validated figure of
    the rows not flagged says so, the all-rows figure beside it is the outliers' size."""
    t = [uncertainty_trial(s, case="ur5", poses=40, outliers=2, drop_outliers=True, cv=3) for s in SEEDS]
    s = summarise_trials(t)
    assert 0.8 <= s["cv_held"] <= 1.25, s
    assert s["cv_all_held"] > 3.0, s  # pooled, the 2 gross rows dominate


def test_a_joint_that_never_moves_is_held_at_its_value_in_the_predicted_figure():
    """The predicted workspace rms covers the joint ranges the data cover (joint 4 at its
    one value): there it is honest; over joint 4's whole range it would not be."""
    t = trials(frozen=3)
    s = summarise_trials(t)
    assert 0.7 <= s["pred_real"] <= 1.4, s
    for x in t:
        pw = x["result"].predicted_workspace(n=200, seed=1)
        assert list(pw["held_joints"]) == ["q4"], pw["held_joints"]
        lo, hi = pw["limits"][3]
        assert lo == hi == pytest.approx(x["result"].held_joints[3])


def test_few_poses_use_student_t_and_warn():
    """8 poses for 20 parameters (4 residual degrees of freedom): Student-t intervals cover
    95 %, where normal ones cover about 88 %, and a warning names the poses that suffice."""
    t = [uncertainty_trial(s, case="ur5", poses=8) for s in range(6000, 6000 + 2 * REPS)]
    s = summarise_trials(t)
    assert 0.905 <= s["cover"] <= 0.99, s
    assert s["cover_normal"] < s["cover"] - 0.02, s
    for x in t:
        res = x["result"]
        assert res.dof == 24 - len(res.identified)
        assert any("few equations" in w and "20 poses would give 3 per parameter" in w
                   for w in res.warnings), res.warnings
        half = res.intervals(0.95)
        n = res.identified[0]
        assert half[n] / res.std_errors[n] == pytest.approx(2.776, abs=2e-3)  # t(0.975, 4)


def test_enough_poses_do_not_warn_and_intervals_are_nearly_normal(clean):
    res = clean[0]["result"]
    assert not any("few equations" in w for w in res.warnings)
    n = res.identified[0]
    assert 1.96 < res.intervals(0.95)[n] / res.std_errors[n] < 2.0
    assert np.isfinite(res.sigma) and res.dof == 180 - len(res.identified)


# -- what the command line says -------------------------------------------------------------------
def _simulated_csv(path, frozen=None, outliers=0, poses=40):
    rng = np.random.default_rng(11)
    robot = kinecal.load_robot("ur5-seed")
    actual = kinecal.random_robot(robot, rng, length_sigma=0.3e-3, angle_sigma=np.radians(0.03))
    q = kinecal.random_configurations(robot, poses, rng)
    if frozen is not None:
        q[:, frozen] = 0.25
    data = kinecal.simulate_measurements(actual, q, rng, noise=0.02e-3, outliers=outliers)
    kinecal.write_measurements(path, data)
    return path


def _calibrate(capsys, tmp_path, csv, *extra):
    rc = main(["calibrate", str(csv), "--robot", "ur5-seed", "--out", str(tmp_path / "cal.yaml"),
               "--fix", "base,tool", "--sigma-mm", "0.02", *extra])
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_verdict_sigma_and_t_intervals(capsys, tmp_path):
    rc, out, err = _calibrate(capsys, tmp_path, _simulated_csv(tmp_path / "d.csv"), "--json")
    assert rc == 0, err
    s = json.loads(out)
    assert s["verdict"]["level"] == "trust", s["verdict"]
    assert s["dof"] == 3 * 40 - len(s["identified"])
    for p in s["parameters"].values():
        assert 1.96 < p["ci95"] / p["std_error"] < 2.0
    rc, out, err = _calibrate(capsys, tmp_path, tmp_path / "d.csv")
    assert out.count("\nverdict: trust (") == 1 and "95% +-" in out
    assert "a-posteriori sigma" in out and "x the assumed measurement noise (0.02 mm per axis)" in out


def test_cli_cross_validation_with_outliers_labels_both_figures(capsys, tmp_path):
    csv = _simulated_csv(tmp_path / "d.csv", outliers=2)
    rc, out, err = _calibrate(capsys, tmp_path, csv, "--loss", "huber", "--cv", "3", "--seed", "1", "--json")
    assert rc == 0, err
    s = json.loads(out)
    assert s["cv_flagged"] == 2 and s["cv_n"] == 38
    assert s["cv_rms_mm"] < 0.1 < 1.0 < s["cv_all_rms_mm"]  # noise 0.02 mm; the outliers 5 mm
    rc, out, err = _calibrate(capsys, tmp_path, csv, "--loss", "huber", "--cv", "3", "--seed", "1")
    assert "3-fold cross-validation (seed 1), the 38 rows not flagged as outliers: mean" in out
    assert "3-fold cross-validation (seed 1), all rows (the 2 flagged included): mean" in out


def test_cli_joint_that_never_moves_and_few_poses(capsys, tmp_path):
    rc, out, err = _calibrate(capsys, tmp_path, _simulated_csv(tmp_path / "d.csv", frozen=3))
    assert rc == 0, err
    assert "q4 at 0.25 as in the data (it never moved" in out
    assert "verdict: check (joint q4 never moved: its held parameters are unknown where it moves)" in out
    rc, out, err = _calibrate(capsys, tmp_path, _simulated_csv(tmp_path / "f.csv", poses=9))
    assert rc == 0, err
    assert "few equations: 27 for 20 parameters" in err and "20 poses would give 3 per parameter" in err
    assert "verdict: check (few equations (1.4 per parameter))" in out


@pytest.mark.parametrize("loss", ["huber", "soft_l1", "linear"])
def test_influence_is_the_derivative_of_scipys_loss(loss):
    """psi = d/dr of the cost c^2 rho((r / c)^2) / 2 that least_squares minimises, and psi'
    its derivative, by central differences."""
    from scipy.optimize._lsq.least_squares import IMPLEMENTED_LOSSES
    from kinecal.calibration._identify import influence
    c = 0.7
    rho = IMPLEMENTED_LOSSES[loss] if loss != "linear" else None

    def cost(r):
        z = (r / c) ** 2
        if rho is None:
            return 0.5 * r ** 2
        out = np.empty((3, len(z)))
        rho(z, out, True)  # scipy fills rho (and rho', rho'') in place
        return 0.5 * c ** 2 * out[0]
    r = np.array([-3.1, -1.2, -0.4, 0.05, 0.3, 0.69, 0.71, 2.5])
    h = 1e-6
    psi, dpsi = influence(r, loss, c)
    np.testing.assert_allclose(psi, (cost(r + h) - cost(r - h)) / (2 * h), atol=1e-7)
    psi_p, _ = influence(r + h, loss, c)
    psi_m, _ = influence(r - h, loss, c)
    np.testing.assert_allclose(dpsi, (psi_p - psi_m) / (2 * h), atol=1e-6)
