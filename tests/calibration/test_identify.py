"""Identifiability and identification on the seed's simulation (issue 2, items 5-7)."""

import numpy as np
import pytest

import kinecal
from recovery import noise_free_recovery

NOISE = 0.05e-3


@pytest.fixture(scope="module")
def seed_robots():
    return kinecal.load_robot("ur5-seed"), kinecal.load_robot("ur5-seed-actual")


def seed_data(ref, act, n, seed, noise=0.0, held=200):
    rng = np.random.default_rng(seed)
    q = kinecal.random_configurations(ref, n, rng)
    qh = kinecal.random_configurations(ref, held, rng)
    return (kinecal.simulate_measurements(act, q, rng, noise=noise),
            kinecal.simulate_measurements(act, qh, rng))


def test_seed_arm_identifiability_position_only(seed_robots):
    ref, act = seed_robots
    data, _ = seed_data(ref, act, 50, 0)
    ident = kinecal.identifiability(ref, data, [n for n in ref.param_names if not n.startswith(("base.", "tool."))])
    held = ident.unidentifiable
    # d2, d3, d4 lie along the parallel axes 2-3-4: one of them (d4) stays, Hayati's beta2, beta3 come in
    assert "d4" in ident.identified and "beta2" in ident.identified and "beta3" in ident.identified
    assert held["d2"].startswith("indistinguishable from") and "d4" in held["d2"]
    assert held["d3"].startswith("indistinguishable from") and "d4" in held["d3"]
    # the flange centre lies on axis 6: theta6 and alpha6 do not move it
    assert held["theta6"] == "no effect on the measurements"
    assert held["alpha6"] == "no effect on the measurements"
    # 20: the flange centre's position fixes d5, d6 and alpha5 only up to one combination
    assert held["alpha5"].startswith("indistinguishable from") and "d5" in held["alpha5"]
    assert ident.rank == len(ident.identified) == 20
    assert np.isfinite(ident.condition_number)


def test_seed_arm_identifiability_with_orientation(seed_robots):
    ref, act = seed_robots
    rng = np.random.default_rng(1)
    q = kinecal.random_configurations(ref, 30, rng)
    data = kinecal.simulate_measurements(act, q, rng, orientation=True)
    ident = kinecal.identifiability(ref, data, [n for n in ref.param_names if not n.startswith(("base.", "tool."))])
    assert "theta6" in ident.identified and "alpha6" in ident.identified
    assert "d2" in ident.unidentifiable and "d3" in ident.unidentifiable


def test_base_and_tool_redundancies_are_named(seed_robots):
    ref, act = seed_robots
    data, _ = seed_data(ref, act, 50, 2)
    ident = kinecal.identifiability(ref, data)
    u = ident.unidentifiable
    assert "base.yaw" in u["theta1"] and "base.z" in u["d1"]
    assert u["tool.roll"] == "no effect on the measurements"  # a point has no orientation


@pytest.mark.parametrize("method", ["lm", "gauss-newton"])
def test_noise_free_seed_recovered_to_machine_precision(seed_robots, method):
    ref, act = seed_robots
    data, held = seed_data(ref, act, 200, 3)
    before = kinecal.evaluate(ref, held)["mean_mm"]
    res = kinecal.calibrate(ref, data, method=method)
    after = kinecal.evaluate(res.robot, held)
    assert before > 10.0  # the seed's arm is centimetres off
    assert after["mean_mm"] < 1e-6 and after["max_mm"] < 1e-5
    assert res.success and res.method == method


def test_noise_free_identification_recovers_the_identified_parameters(seed_robots):
    ref, _ = seed_robots
    rng = np.random.default_rng(4)
    q = kinecal.random_configurations(ref, 200, rng)
    probe = kinecal.simulate_measurements(ref, q, rng)
    ident = kinecal.identifiability(ref, probe, [n for n in ref.param_names if not n.startswith(("base.", "tool."))])
    # an actual robot that differs from the reference in the identifiable parameters only:
    # then each of them has one true value, and identification must return it
    actual = kinecal.random_robot(ref, rng, length_sigma=2e-3, angle_sigma=np.radians(0.5),
                                  names=ident.identified)
    data = kinecal.simulate_measurements(actual, q, rng)
    res = kinecal.calibrate(ref, data, fix=["base", "tool"])
    assert res.identified == ident.identified
    for n in res.identified:
        assert abs(res.robot.param(n) - actual.param(n)) < 1e-10, n


def test_gauss_newton_reaches_the_lm_answer(seed_robots):
    ref, act = seed_robots
    data, _ = seed_data(ref, act, 60, 5, noise=NOISE)
    lm = kinecal.calibrate(ref, data)
    gn = kinecal.calibrate(ref, data, method="gauss-newton")
    assert lm.identified == gn.identified
    np.testing.assert_allclose(gn.x, lm.x, atol=1e-10)
    assert abs(gn.cost - lm.cost) < 1e-9 * max(lm.cost, 1.0)


def test_noisy_held_out_error_at_the_statistical_floor(seed_robots):
    """Observed held-out error over seeds within 10% of sigma^2 (J^T J)^-1's prediction."""
    ref, act = seed_robots
    observed, predicted = [], []
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        q = kinecal.random_configurations(ref, 50, rng)
        data = kinecal.simulate_measurements(act, q, rng, noise=NOISE)
        res = kinecal.calibrate(ref, data)
        qh = kinecal.random_configurations(ref, 300, rng)
        truth = kinecal.forward_kinematics(act, qh)[:, :3, 3]
        err = np.linalg.norm(kinecal.forward_kinematics(res.robot, qh)[:, :3, 3] - truth, axis=1)
        observed.append(np.mean(err ** 2))
        predicted.append(np.mean(kinecal.predicted_position_std(res, qh) ** 2))
    ratio = np.sqrt(np.mean(observed) / np.mean(predicted))
    assert 0.9 < ratio < 1.1, ratio
    # and the floor is far below the seed's 33 mm: a few hundredths of a millimetre
    assert np.sqrt(np.mean(observed)) * 1e3 < 0.1


def test_standard_errors_are_honest():
    """Normalised errors (x_hat - x_true) / se over repetitions: mean z^2 near 1."""
    nominal = kinecal.load_robot("ur10e")
    rng = np.random.default_rng(7)
    q = kinecal.random_configurations(nominal, 60, rng)
    probe = kinecal.simulate_measurements(nominal, q, rng)
    ident = kinecal.identifiability(nominal, probe)
    z2 = []
    for rep in range(25):
        rng = np.random.default_rng(1000 + rep)
        # perturb only identified parameters, so that the truth is defined in this parametrisation
        actual = kinecal.random_robot(nominal, rng, names=[n for n in ident.identified
                                                           if not n.startswith(("base.", "tool."))])
        data = kinecal.simulate_measurements(actual, q, rng, noise=0.03e-3)
        res = kinecal.calibrate(nominal, data, register=False)
        assert res.identified == ident.identified
        for n in res.identified:
            z2.append(((res.robot.param(n) - actual.param(n)) / res.std_errors[n]) ** 2)
    z2 = np.array(z2)
    assert 0.8 < z2.mean() < 1.2, z2.mean()


def test_weights_scale_the_residuals():
    ref = kinecal.load_robot("ur5-seed")
    rng = np.random.default_rng(3)
    q = kinecal.random_configurations(ref, 10, rng)
    data = kinecal.simulate_measurements(kinecal.load_robot("ur5-seed-actual"), q, rng, orientation=True)
    r1, _ = kinecal.residuals(ref, data.with_sigmas(1e-3, 1e-2), jacobian=False)
    r2, _ = kinecal.residuals(ref, data.with_sigmas(2e-3, 1e-2), jacobian=False)
    np.testing.assert_allclose(r2[:30], r1[:30] / 2)
    np.testing.assert_allclose(r2[30:], r1[30:])


def test_residual_jacobian_matches_central_differences_with_orientation():
    ref = kinecal.load_robot("ur5-seed")
    act = kinecal.load_robot("ur5-seed-actual")
    rng = np.random.default_rng(12)
    q = kinecal.random_configurations(ref, 8, rng)
    data = kinecal.simulate_measurements(act, q, rng, orientation=True)
    r, J = kinecal.residuals(ref, data)  # large residuals: the J_l^-1 factor matters
    x = ref.params
    h = 1e-6
    for k in range(len(x)):
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        num = (kinecal.residuals(ref.with_params(xp), data, jacobian=False)[0]
               - kinecal.residuals(ref.with_params(xm), data, jacobian=False)[0]) / (2 * h)
        assert np.abs(num - J[:, k]).max() < 1e-8 * max(1.0, np.abs(J[:, k]).max()), ref.param_names[k]


def test_calibrate_rejects_bad_arguments(seed_robots):
    ref, act = seed_robots
    data, _ = seed_data(ref, act, 20, 6)
    with pytest.raises(kinecal.InputError, match="unknown method 'newton'"):
        kinecal.calibrate(ref, data, method="newton")
    with pytest.raises(kinecal.InputError, match="unknown loss"):
        kinecal.calibrate(ref, data, loss="cauchy2")
    with pytest.raises(kinecal.InputError, match="unknown parameter or group 'bse'.*'base'"):
        kinecal.calibrate(ref, data, fix=["bse"])
    with pytest.raises(kinecal.InputError, match="identify no parameter"):
        kinecal.calibrate(ref, data, fix=["base", "tool", "joints"])
    few = data.subset([0])
    with pytest.raises(kinecal.InputError, match="1 row .*too few poses"):
        kinecal.calibrate(ref, few, fix=["base", "tool"])


def test_simulation_is_reproducible_from_its_seed():
    ref = kinecal.load_robot("ur5-seed")
    a = kinecal.simulate_measurements(ref, kinecal.random_configurations(ref, 5, 42), 42, noise=1e-4)
    b = kinecal.simulate_measurements(ref, kinecal.random_configurations(ref, 5, 42), 42, noise=1e-4)
    np.testing.assert_array_equal(a.position, b.position)
    q = kinecal.random_configurations(ref, 100, 1)
    assert np.all((q >= ref.limits[:, 0]) & (q <= ref.limits[:, 1]))


def test_a_dependency_of_several_columns_together_is_held():
    # Found by hypothesis (explore profile): an R-R-P-R-R arm whose last joint moves through
    # 0.01 rad. Every column is 1e-8 away from the span of those before it, yet the set's
    # scaled condition number was 2.5e8 and LM crawled to its evaluation limit on noise-free
    # data. The last-admitted parameter of the weakest direction is held instead.
    rows = [dict(theta=1.5, d=0.1593, a=-0.060955062902736445, alpha=0.0, beta=0.0),
            dict(theta=-0.5723, d=0.0, a=0.06277460429051862, alpha=0.0, beta=0.0),
            dict(theta=-2.2539113389511254, d=-0.36380030818980846, a=0.0, alpha=-0.681831429246599, beta=0.0),
            dict(theta=0.0, d=0.0, a=0.0, alpha=0.0, beta=-0.03450216627206325),
            dict(theta=0.0, d=0.7036337834145373, a=0.0, alpha=0.0, beta=0.0)]
    tool = np.eye(4)
    tool[0, 3] = 0.05
    robot = kinecal.dh_robot(rows, "standard", joint_types=["revolute", "revolute", "prismatic", "revolute", "revolute"],
                             limits=[[-0.5723, 0.31515267], [-np.inf, np.inf], [-np.inf, np.inf],
                                     [-np.inf, np.inf], [0.0, 0.01]], tool=tool)
    err, ident = noise_free_recovery(robot, np.random.default_rng(0))
    together = {k: v for k, v in ident.unidentifiable.items() if "together" in v}
    assert list(together) == ["theta3"] and "theta2" in together["theta3"]
    assert ident.condition_number <= 1e8
    assert err < 1e-8


def test_a_together_dependency_dominated_by_one_column_still_names_its_partners():
    # 20 nearly parallel unit columns and a 21st close to minus their mean: each is more than
    # 1e-8 from the span of those before it, the set's condition number is above 1e8, and the
    # weakest direction is the 21st column with components of 1/20 on each of the others,
    # all below a tenth of its own; the held column must still name whom it depends on
    robot = kinecal.load_robot("ur10e")
    names = list(robot.param_names)
    sel = kinecal.calibration._identifiability.preference_order(robot, names)[:21]
    J = np.zeros((60, len(names)))
    cols = []
    for j in range(20):
        c = np.zeros(60)
        c[0], c[j + 1] = 1.0, 1e-3
        cols.append(c / np.linalg.norm(c))
    last = -sum(cols) / np.linalg.norm(sum(cols))
    last[50] = 3e-8
    for n, c in zip(sel, cols + [last]):
        J[:, names.index(n)] = c
    ident = kinecal.identifiability(robot, None, sel, J=J)
    together = {k: v for k, v in ident.unidentifiable.items() if "together" in v}
    assert list(together) == [sel[20]]
    partners = together[sel[20]].split("indistinguishable from ")[1].split(" together")[0].split(", ")
    assert len(partners) == 4 and set(partners) <= set(sel[:20])
    assert ident.identified == tuple(sel[:20]) and ident.condition_number <= 1e8
