"""Both dynamics models against `spw eval`, batches against loops, physics
consistency, payloads, and bad input."""

import numpy as np
import pytest

import spw

PAYLOAD = {"payload_mass": 0.02, "payload_offset": [0.001, -0.002, 0.015]}


def models():
    mech = spw.Mechanism()
    return {
        "full": spw.FullModel(mech),
        "lumped": spw.LumpedModel(mech, variant="paper"),
    }


@pytest.mark.parametrize("kind", ["full", "lumped"])
def test_every_term_equals_spw_eval(kind, spw_eval, states):
    model = models()[kind]
    q, qd, tau = states["q"], states["qd"], states["tau"]
    requests = []
    for i in range(len(q)):
        s = {"model": kind, "q": q[i].tolist(), "qd": qd[i].tolist()}
        requests.append({"op": "dynamics", **s})
        requests.append({"op": "dynamics", "model": kind, "q": q[i].tolist(), "qd": [0, 0, 0]})
        requests.append({"op": "forward_dynamics", **s, "tau": tau[i].tolist()})
        requests.append({"op": "energy", **s})
    replies = spw_eval(requests)
    for i in range(len(q)):
        dyn, dyn0, fd, en = replies[4 * i : 4 * i + 4]
        assert model.mass_matrix(q[i]).tolist() == dyn["M"]
        assert model.velocity_product(q[i], qd[i]).tolist() == dyn["c"]
        assert model.gravity(q[i]).tolist() == dyn0["g"]
        assert model.forward_dynamics(q[i], qd[i], tau[i]).tolist() == fd["qdd"]
        assert model.energy(q[i], qd[i]) == (en["kinetic"], en["potential"])


def test_payload_equals_spw_eval(spw_eval, states):
    q, qd, tau = states["q"][:20], states["qd"][:20], states["tau"][:20]
    by_kwargs = spw.FullModel(spw.Mechanism(), **PAYLOAD)
    by_mechanism = spw.FullModel(spw.Mechanism(**PAYLOAD))
    requests = [
        {"op": "forward_dynamics", "mechanism": PAYLOAD, "q": a.tolist(), "qd": b.tolist(), "tau": c.tolist()}
        for a, b, c in zip(q, qd, tau)
    ]
    replies = spw_eval(requests)
    expected = np.array([r["qdd"] for r in replies])
    assert np.array_equal(by_kwargs.forward_dynamics(q, qd, tau), expected)
    assert np.array_equal(by_mechanism.forward_dynamics(q, qd, tau), expected)
    assert by_kwargs.mechanism.params["payload_mass"] == 0.02
    # A payload changes the answer (the test can fail).
    assert not np.array_equal(spw.FullModel().forward_dynamics(q, qd, tau), expected)
    with pytest.raises(spw.SpwError, match="the lumped model has no payload"):
        spw.LumpedModel(spw.Mechanism(**PAYLOAD))


@pytest.mark.parametrize("kind", ["full", "lumped"])
def test_batches_equal_loops(kind, states):
    model = models()[kind]
    q, qd, tau, qdd = (np.tile(states[k], (25, 1)) for k in ("q", "qd", "tau", "qdd"))
    n = len(q)
    assert n == 5000  # several threads, no GIL
    m = model.mass_matrix(q)
    assert m.shape == (n, 3, 3) and m.dtype == np.float64
    assert np.array_equal(m, np.array([model.mass_matrix(x) for x in q]))
    c = model.velocity_product(q, qd)
    assert np.array_equal(c, np.array([model.velocity_product(a, b) for a, b in zip(q, qd)]))
    g = model.gravity(q)
    assert np.array_equal(g, np.array([model.gravity(x) for x in q]))
    t = model.inverse_dynamics(q, qd, qdd)
    assert np.array_equal(t, np.array([model.inverse_dynamics(a, b, d) for a, b, d in zip(q, qd, qdd)]))
    a = model.forward_dynamics(q, qd, tau)
    assert np.array_equal(a, np.array([model.forward_dynamics(x, y, z) for x, y, z in zip(q, qd, tau)]))
    kin, pot = model.energy(q, qd)
    assert kin.shape == (n,) and pot.shape == (n,)
    loop = [model.energy(x, y) for x, y in zip(q, qd)]
    assert np.array_equal(kin, [e[0] for e in loop]) and np.array_equal(pot, [e[1] for e in loop])


@pytest.mark.parametrize("kind", ["full", "lumped"])
def test_terms_are_one_equation_of_motion(kind, states):
    """tau = M qdd + c + g (eq. 7), forward and inverse dynamics inverse of each other,
    kinetic energy qd^T M qd / 2: the pieces agree to rounding."""
    model = models()[kind]
    q, qd, tau = states["q"], states["qd"], states["tau"]
    m, c, g = model.mass_matrix(q), model.velocity_product(q, qd), model.gravity(q)
    qdd = model.forward_dynamics(q, qd, tau)
    assert np.max(np.abs(np.einsum("nij,nj->ni", m, qdd) + c + g - tau)) < 1e-15
    assert np.max(np.abs(model.inverse_dynamics(q, qd, qdd) - tau)) < 1e-15
    kin, _ = model.energy(q, qd)
    assert np.max(np.abs(kin - 0.5 * np.einsum("ni,nij,nj->n", qd, m, qd))) < 1e-18
    assert np.allclose(m, np.transpose(m, (0, 2, 1)), rtol=0, atol=1e-18)


def test_gravity_is_the_gradient_of_the_potential(states):
    """g(q) = dV/dq, by central differences (step 1e-6 rad: error about 1e-12 of g)."""
    model = spw.FullModel()
    h = 1e-6
    for q in states["q"][:20]:
        grad = []
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = h
            _, vp = model.energy(q + dq, np.zeros(3))
            _, vm = model.energy(q - dq, np.zeros(3))
            grad.append((vp - vm) / (2 * h))
        assert np.allclose(model.gravity(q), grad, rtol=1e-7, atol=1e-10)


def test_bad_input():
    model = spw.FullModel()
    q = np.array([0.5, 0.5, 0.5])
    with pytest.raises(spw.SpwError, match=r"`q` and `tau` must have the same shape.*\(3,\) and \(2, 3\)"):
        model.forward_dynamics(q, q, np.zeros((2, 3)))
    with pytest.raises(spw.SpwError, match=r"`qd` must have shape \(3,\) or \(N, 3\), got \(2,\)"):
        model.velocity_product(q, [1.0, 2.0])
    with pytest.raises(spw.SpwError, match="non-finite number in `tau`"):
        model.forward_dynamics(q, q, [0.0, np.nan, 0.0])
    with pytest.raises(spw.SpwError, match="non-finite number in `qd`"):
        model.energy(q, [np.inf, 0.0, 0.0])
    with pytest.raises(spw.SpwError, match="non-finite number in `qdd`"):
        model.inverse_dynamics(q, q, [np.nan, 0.0, 0.0])
    with pytest.raises(spw.SingularError):
        model.mass_matrix([np.pi / 2] * 3)
    with pytest.raises(spw.SpwError, match='`variant` must be "paper" or "consistent"'):
        spw.LumpedModel(variant="exact")
    assert spw.LumpedModel(variant="consistent").variant == "consistent"


def test_every_argument_form_gives_the_same_numbers(states):
    """The binding reads a float64 array in place (a small one by its
    strides, a batch as a view of any layout) and converts anything else
    through NumPy: every form of the same numbers gives the same bits."""
    model = spw.FullModel()
    q, qd, tau = states["q"], states["qd"], states["tau"]
    expected = model.forward_dynamics(q, qd, tau)
    one = expected[7]
    assert np.array_equal(model.forward_dynamics(q[7], qd[7], tau[7]), one)

    # One state: a strided (3,) view, a column of a Fortran array, a list,
    # a read-only array, a subclass, big-endian bytes (another descriptor),
    # an unaligned buffer, a negative stride.
    wide = np.zeros(6)
    wide[::2] = q[7]
    fortran = np.asfortranarray(np.stack([qd[7], qd[7]], axis=1))
    frozen = tau[7].copy()
    frozen.flags.writeable = False
    raw = np.zeros(4 * 8 + 1, dtype=np.uint8)
    unaligned = raw[1:25].view(np.float64)
    unaligned[:] = tau[7]
    assert not unaligned.flags.aligned

    class Sub(np.ndarray):
        pass

    forms = [
        (wide[::2], qd[7], tau[7]),
        (q[7], fortran[:, 1], tau[7]),
        (q[7].tolist(), tuple(qd[7]), list(tau[7])),
        (q[7], qd[7], frozen),
        (q[7].view(Sub), qd[7], tau[7]),
        (q[7].astype(">f8"), qd[7], tau[7]),
        (q[7], qd[7], unaligned),
        (q[7][::-1].copy()[::-1], qd[7], tau[7]),  # negative stride
    ]
    for args in forms:
        assert np.array_equal(model.forward_dynamics(*args), one), args
    ints = model.forward_dynamics(np.array([0, 1, 1]), np.zeros(3, dtype=np.int32), [0, 0, 0])
    assert np.array_equal(ints, model.forward_dynamics([0.0, 1.0, 1.0], [0.0] * 3, [0.0] * 3))

    # A batch: strided rows, a Fortran-order array, a column slice, a
    # read-only array, lists, big-endian bytes, negative strides.
    spread = np.zeros((2 * len(q), 3))
    spread[::2] = q
    columns = np.zeros((len(qd), 5))
    columns[:, 1:4] = qd
    ro = tau.copy()
    ro.flags.writeable = False
    assert np.array_equal(model.forward_dynamics(spread[::2], np.asfortranarray(qd), tau), expected)
    assert np.array_equal(model.forward_dynamics(q, columns[:, 1:4], ro), expected)
    assert np.array_equal(model.forward_dynamics(q.tolist(), qd.astype(">f8"), tau), expected)
    assert np.array_equal(model.forward_dynamics(q[::-1].copy()[::-1], qd, tau[:, ::-1].copy()[:, ::-1]), expected)
    # Results are fresh C-order float64 arrays that own their memory.
    for out in (model.forward_dynamics(q[7], qd[7], tau[7]), expected, model.mass_matrix(q)):
        assert out.dtype == np.float64 and out.flags.c_contiguous and out.flags.owndata
        assert out.flags.writeable
    assert model.mass_matrix(q[:0]).shape == (0, 3, 3)


def test_first_failing_row_of_a_parallel_batch():
    """A batch long enough to be split across threads reports its first bad
    row in row order, whichever thread meets it first."""
    model = spw.FullModel()
    q = np.tile([0.5, 0.5, 0.5], (10_000, 1))
    tau = np.zeros((10_000, 3))
    tau[9_000, 1] = np.nan
    tau[4_500, 2] = np.inf
    with pytest.raises(spw.SpwError, match="^row 4500: non-finite number in `tau`"):
        model.forward_dynamics(q, np.zeros((10_000, 3)), tau)
