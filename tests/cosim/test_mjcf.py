"""The MJCF model under MuJoCo: it loads, its keyframe closes the loops,
and its constrained dynamics are spw's full model."""

import json

import mujoco
import numpy as np
import pytest

import master


def load(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    m.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
    return m, mujoco.MjData(m)


def test_the_model_loads_with_ten_bodies_three_loops_and_three_motors(mjcf):
    m, _ = load(mjcf)
    assert m.nbody == 11  # the world and the ten bodies
    assert m.neq == 3 and all(m.eq_type == mujoco.mjtEq.mjEQ_CONNECT)
    assert m.nu == 3 and m.nv == 12
    names = [m.body(i).name for i in range(1, m.nbody)]
    assert sorted(names) == sorted(
        [f"{k}{i}" for k in ("rotor", "master", "driven") for i in (1, 2, 3)] + ["platform"])


def test_the_keyframe_closes_the_loops_to_1e_9_m_at_spws_pose(mjcf, spw_eval):
    m, d = load(mjcf)
    mujoco.mj_resetDataKeyframe(m, d, m.key("initial").id)
    mujoco.mj_forward(m, d)
    assert d.ne == 9
    assert np.abs(d.efc_pos[: d.ne]).max() <= 1e-9
    q = list(d.qpos[:3])
    p = spw_eval(op="fk", q=q)["p"]
    assert np.abs(d.site_xpos[m.site("platform_centre").id] - p).max() <= 1e-12


class State:
    """Puts spw's state (q, qd) into MuJoCo's coordinates: the joint angles,
    the platform pose from spw's forward kinematics, the platform joints'
    angles that close the loops, and the velocities that keep them closed
    (solved with MuJoCo's own constraint Jacobian)."""

    def __init__(self, m, d, spw_eval):
        self.m, self.d, self.spw_eval = m, d, spw_eval
        mujoco.mj_resetDataKeyframe(m, d, m.key("initial").id)
        self.R0 = np.array(spw_eval(op="fk", q=list(d.qpos[:3]))["R"])

    def set(self, q, qd):
        m, d = self.m, self.d
        fk = self.spw_eval(op="fk", q=list(q))
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, (np.array(fk["R"]) @ self.R0.T).flatten())
        d.qpos[:3], d.qpos[3:6], d.qpos[6:10], d.qpos[10:13] = q, fk["p"], quat, 0.0
        mujoco.mj_kinematics(m, d)
        for i in range(3):
            b = m.body(f"driven{i + 1}").id
            axis = d.xaxis[m.joint(f"platform_joint{i + 1}").id]
            tip = d.xmat[b].reshape(3, 3) @ (2 * m.body_ipos[b])
            target = d.site_xpos[m.site(f"knee{i + 1}").id] - d.xpos[b]
            d.qpos[10 + i] = np.arctan2(axis @ np.cross(tip, target), tip @ target)
        mujoco.mj_forward(m, d)
        jc = d.efc_J[: d.ne * m.nv].reshape(d.ne, m.nv)
        d.qvel[:3] = qd
        d.qvel[3:] = np.linalg.solve(jc[:, 3:], -jc[:, :3] @ qd)
        mujoco.mj_forward(m, d)
        return np.abs(d.efc_pos[: d.ne]).max(), np.abs(d.efc_vel[: d.ne]).max()

    def residual(self, qpos):
        d2 = mujoco.MjData(self.m)
        d2.qpos[:] = qpos
        mujoco.mj_kinematics(self.m, d2)
        mujoco.mj_comPos(self.m, d2)
        mujoco.mj_makeConstraint(self.m, d2)
        return d2.efc_pos[: d2.ne].copy()

    def exact_qacc(self, tau):
        """MuJoCo's model with its loops closed exactly: M qacc + bias = tau + J^T f,
        J qacc = -Jdot qvel, with M, the bias forces and J from MuJoCo and
        Jdot qvel the second derivative of MuJoCo's loop residual along qvel."""
        m, d = self.m, self.d
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, M, d.qM)
        jc = d.efc_J[: d.ne * m.nv].reshape(d.ne, m.nv).copy()
        h = 1e-4
        plus, minus = d.qpos.copy(), d.qpos.copy()
        mujoco.mj_integratePos(m, plus, d.qvel, h)
        mujoco.mj_integratePos(m, minus, d.qvel, -h)
        jdot_v = (self.residual(plus) - 2 * self.residual(d.qpos) + self.residual(minus)) / h**2
        force = np.zeros(m.nv)
        force[:3] = tau
        kkt = np.block([[M, jc.T], [jc, np.zeros((d.ne, d.ne))]])
        rhs = np.concatenate([force - d.qfrc_bias, -jdot_v])
        return np.linalg.solve(kkt, rhs)[: m.nv]


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    ref = master.paper_reference(0.25)
    for k in range(n):
        r = ref[k % len(ref)]
        yield (np.array(r["q"]) + rng.uniform(-0.1, 0.1, 3), rng.uniform(-2, 2, 3),
               rng.uniform(-0.3, 0.3, 3))


def test_constrained_dynamics_at_20_random_states_agree_with_spws_full_model_to_1e_6(mjcf, spw_eval):
    m, d = load(mjcf)
    state = State(m, d, spw_eval)
    worst = 0.0
    for q, qd, tau in random_states(20, 7):
        pos, vel = state.set(q, qd)
        assert pos <= 1e-12 and vel <= 1e-12, (pos, vel)
        expect = np.array(spw_eval(op="forward_dynamics", q=list(q), qd=list(qd), tau=list(tau))["qdd"])
        got = state.exact_qacc(tau)[:3]
        worst = max(worst, np.abs(got - expect).max() / np.abs(expect).max())
        # MuJoCo's kinetic and potential energy are spw's (inertias, geometry, velocities).
        m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        mujoco.mj_forward(m, d)
        e = spw_eval(op="energy", q=list(q), qd=list(qd))
        assert d.energy[1] == pytest.approx(e["kinetic"], rel=1e-8)
        assert d.energy[0] == pytest.approx(e["potential"], rel=1e-12)
    print(f"worst relative difference of the joint accelerations: {worst:.2e}")
    assert worst <= 1e-6, worst


def test_mujocos_own_soft_solver_at_rest_is_within_its_impedance(mjcf, spw_eval):
    """At rest MuJoCo's solver misses the rigid answer by about (1 - d), d
    the constraint impedance (0.9999 at most): docs/cosimulation.md."""
    m, d = load(mjcf)
    state = State(m, d, spw_eval)
    for q, _, tau in random_states(5, 3):
        state.set(q, np.zeros(3))
        expect = np.array(spw_eval(op="forward_dynamics", q=list(q), qd=[0, 0, 0], tau=list(tau))["qdd"])
        errors = []
        for impedance in (0.999, 0.9999):
            m.eq_solimp[:, 0] = m.eq_solimp[:, 1] = impedance
            d.ctrl[:] = tau
            mujoco.mj_forward(m, d)
            errors.append(np.abs(d.qacc[:3] - expect).max() / np.abs(expect).max())
        assert errors[1] <= 1e-3, errors
        assert errors[0] > 5 * errors[1], errors
