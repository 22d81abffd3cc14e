"""TIAGo's full model (issue 6): FIGAROH's parameter sets differ from kinecal's by a structural
tie that its non-pivoted QR breaks by floating-point rounding; in exact arithmetic its own rule
selects kinecal's set. ``benchmarks/real_data.py --ties`` prints the table of
docs/real-data.md from the same functions.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import kinecal
from kinecal.calibration._errormodels import candidate_parameters

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))


@pytest.fixture(scope="module")
def tiago(real_data):  # fails, not skips, without ../shared
    import real_data
    with warnings.catch_warnings():  # TIAGo's <calibration> tag, its torso above its limit
        warnings.simplefilter("ignore")
        robot, train, held = real_data.tiago()
        six, cand = real_data.six_per_joint(robot)
        own = kinecal.calibrate(six, train, free=cand)
    return robot, train, held, six, cand, own


def test_ordered_residuals_are_qr_diagonal_where_exact():
    from real_data import ordered_residuals
    rng = np.random.default_rng(6)
    A = rng.normal(size=(20, 5))
    kept, res = ordered_residuals(A, 1e-9)
    assert kept.all()
    np.testing.assert_allclose(res, np.abs(np.diag(np.linalg.qr(A, mode="r"))), rtol=1e-10)
    # a dependent column is held and does not use up a direction: the next one keeps its residual
    B = np.column_stack([A[:, 0], A[:, 1], A[:, 0] - 2 * A[:, 1], A[:, 2]])
    kept, res = ordered_residuals(B, 1e-9)
    assert kept.tolist() == [True, True, False, True]
    assert res[2] < 1e-12
    assert res[3] == pytest.approx(np.abs(np.linalg.qr(A[:, :3], mode="r")[2, 2]), rel=1e-10)
    assert ordered_residuals(B, 1e-9, always=3)[0].tolist() == [True, True, True, True]


def test_six_per_joint_is_the_same_chain(tiago):
    robot, train, _, six, cand, _ = tiago
    q = kinecal.random_configurations(robot, 20, 3)
    np.testing.assert_allclose(kinecal.forward_kinematics(six, q), kinecal.forward_kinematics(robot, q),
                               atol=1e-12)
    assert len(cand) == 12 + 6 * robot.n_joints


def test_kinecal_full_is_the_documented_31(tiago):
    robot, train, held, six, _, own = tiago
    full = kinecal.calibrate(robot, train, free=candidate_parameters(robot, "full"))
    assert full.rank == 31 and own.rank == 31
    # the six-per-joint chain spans the same placement errors: the same fit
    assert own.rms_mm == pytest.approx(full.rms_mm, abs=1e-6)
    assert full.rms_mm == pytest.approx(1.655, abs=5e-4)
    assert kinecal.evaluate(own.robot, held)["rms_mm"] == pytest.approx(
        kinecal.evaluate(full.robot, held)["rms_mm"], abs=1e-5)


def test_figaroh_exact_rule_selects_kinecals_set(tiago):
    from real_data import figaroh_select
    _, train, _, six, cand, own = tiago
    kept, dropped, _ = figaroh_select(six, cand, train, exact=True)
    assert set(kept) == set(own.identified)
    assert list(dropped) == ["arm_7_joint.dpz"]  # absorbed by the marker point, as FIGAROH's protocol says


def test_numpy_qr_loses_a_parameter_by_rounding(tiago):
    from real_data import figaroh_select
    _, train, _, six, cand, own = tiago
    exact, _, residual = figaroh_select(six, cand, train, exact=True)
    qr, _, diag = figaroh_select(six, cand, train, exact=False)
    lost = "arm_2_joint.dpz"
    assert residual[lost] > 1  # 2.63 (m/m over 37 configurations): clearly independent
    # after an exactly dependent column, |R_ii| is rounding, not the residual: 1.4e-15 with
    # this machine's LAPACK, 1.3e-4 with the rows in the tool frame; whether it falls below
    # FIGAROH's 1e-6 is the platform's (figaroh-plus#113), so both outcomes are checked
    assert diag[lost] < 1e-3 * residual[lost]
    if diag[lost] <= 1e-6:
        assert set(qr) == set(exact) - {lost}
        assert kinecal.calibrate(six, train, free=qr).rank == 30
    else:
        assert set(qr) == set(exact)
