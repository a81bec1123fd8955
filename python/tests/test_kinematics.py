"""Mechanism and kinematics against `spw eval`, batches against loops, and bad input."""

import numpy as np
import pytest

import spw


def test_mechanism_defaults_and_params():
    m = spw.Mechanism()
    p = m.params
    assert p["base_radius"] == 0.02 and p["master_length"] == 0.1 and p["platform_mass"] == 0.05
    # The link inertias resolve to uniform rods, m L^2 / 12.
    assert p["master_link_inertia"] == 0.02 * 0.1**2 / 12
    assert "payload_mass" not in p
    m2 = spw.Mechanism(platform_mass=0.06, payload_mass=0.01, payload_offset=[0, 0, 0.01])
    assert m2.params["platform_mass"] == 0.06
    assert m2.params["payload_mass"] == 0.01
    assert m2.params["payload_offset"] == [0.0, 0.0, 0.01]
    assert m2 != m and spw.Mechanism() == m


def test_mechanism_rejects_bad_keys_with_spw_message():
    with pytest.raises(spw.SpwError, match="unknown field `platform_mas`"):
        spw.Mechanism(platform_mas=0.06)
    with pytest.raises(ValueError, match="platform_mass"):
        spw.Mechanism(platform_mass=-1.0)
    with pytest.raises(spw.SpwError, match="unsupported mechanism"):
        spw.Mechanism(base_radius=0.03)


def test_ik_fk_jacobian_equal_spw_eval(spw_eval, states):
    mech = spw.Mechanism()
    p, q = states["p"], states["q"]
    requests = []
    for i in range(len(p)):
        requests.append({"op": "ik", "p": p[i].tolist()})
        requests.append({"op": "fk", "q": q[i].tolist()})
        requests.append({"op": "jacobian", "q": q[i].tolist()})
    replies = spw_eval(requests)
    for i in range(len(p)):
        ik, fk, jac = replies[3 * i : 3 * i + 3]
        assert spw.inverse_kinematics(mech, p[i]).tolist() == ik["q"]
        assert spw.forward_kinematics(mech, q[i]).tolist() == fk["p"]
        pp, rot = spw.forward_kinematics_pose(mech, q[i])
        assert pp.tolist() == fk["p"] and rot.tolist() == fk["R"]
        assert spw.jacobian(mech, q[i]).tolist() == jac["J"]


def test_knee_in_and_other_mechanism_equal_spw_eval(spw_eval):
    mech = spw.Mechanism(master_length=0.12, driven_length=0.12)
    p = [0.01, -0.02, 0.11]
    [reply] = spw_eval(
        [{"op": "ik", "p": p, "mode": "in", "mechanism": {"master_length": 0.12, "driven_length": 0.12}}]
    )
    assert spw.inverse_kinematics(mech, np.array(p), knee="in").tolist() == reply["q"]
    mixed = spw.inverse_kinematics(mech, p, knee=["in", "out", "in"])
    assert mixed[0] == reply["q"][0] and mixed[2] == reply["q"][2]


def test_batches_equal_loops(states):
    mech = spw.Mechanism()
    p, q = states["p"], states["q"]
    # Long enough to run on several threads without the GIL.
    big_p = np.tile(p, (30, 1))
    big_q = np.tile(q, (30, 1))
    qb = spw.inverse_kinematics(mech, big_p)
    assert qb.shape == (6000, 3) and qb.dtype == np.float64
    assert np.array_equal(qb, np.array([spw.inverse_kinematics(mech, x) for x in big_p]))
    pb = spw.forward_kinematics(mech, big_q)
    assert np.array_equal(pb, np.array([spw.forward_kinematics(mech, x) for x in big_q]))
    jb = spw.jacobian(mech, big_q)
    assert jb.shape == (6000, 3, 3)
    assert np.array_equal(jb, np.array([spw.jacobian(mech, x) for x in big_q]))
    # Strided and non-contiguous input reads the same numbers.
    fortran = np.asfortranarray(big_q)
    assert np.array_equal(spw.forward_kinematics(mech, fortran), pb)
    assert np.array_equal(spw.forward_kinematics(mech, big_q[::2]), pb[::2])


def test_round_trip_is_exact_to_rounding(states):
    mech = spw.Mechanism()
    p = spw.forward_kinematics(mech, spw.inverse_kinematics(mech, states["p"]))
    assert np.max(np.abs(p - states["p"])) < 1e-15


def test_bad_shapes_nan_unreachable():
    mech = spw.Mechanism()
    with pytest.raises(spw.SpwError, match=r"`p` must have shape \(3,\) or \(N, 3\), got \(4,\)"):
        spw.inverse_kinematics(mech, [0.0, 0.0, 0.1, 0.0])
    with pytest.raises(spw.SpwError, match=r"got \(2, 2\)"):
        spw.forward_kinematics(mech, np.zeros((2, 2)))
    with pytest.raises(spw.SpwError, match=r"got \(1, 1, 3\)"):
        spw.jacobian(mech, np.zeros((1, 1, 3)))
    with pytest.raises(spw.SpwError, match="non-finite number in `p`"):
        spw.inverse_kinematics(mech, [0.0, np.nan, 0.1])
    with pytest.raises(spw.SpwError, match="non-finite number in `q`"):
        spw.forward_kinematics(mech, [0.0, np.inf, 0.1])
    with pytest.raises(spw.UnreachableError, match="leg 1 cannot reach it, out of reach by about"):
        spw.inverse_kinematics(mech, [0.0, 0.0, 1.0])
    batch = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, 0.1], [0.0, 0.0, 1.0]])
    with pytest.raises(spw.UnreachableError, match="^row 2: unreachable point"):
        spw.inverse_kinematics(mech, batch)
    with pytest.raises(spw.SpwError, match="`knee` must be"):
        spw.inverse_kinematics(mech, [0.0, 0.0, 0.1], knee="sideways")
    with pytest.raises(ValueError, match="could not convert string to float"):
        spw.inverse_kinematics(mech, "not numbers")


def test_singular_configuration_raises():
    mech = spw.Mechanism()
    # All three master links along the platform direction: far beyond the cond limit.
    with pytest.raises(spw.SingularError, match="singular configuration"):
        spw.jacobian(mech, [np.pi / 2, np.pi / 2, np.pi / 2])
