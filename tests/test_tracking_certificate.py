"""The tracked Hill solve's certificate and its two evaluations of the Newton function.

* Two Floquet classes closer than COPY_RTOL x scale (modulo i Omega) are distinct unless
  their shifted hyper-vectors agree (the dense solve's copy rule): on the anisotropic tube
  at 316.5 rpm two classes lie 0.014 1/s apart, within 1e-5 x the largest |rho|; the
  tracked solve certifies that speed and agrees with the dense robust solve there.
* A duplicated root and a shifted copy of a root (same class, vectors agreeing) are still
  refused.
* Newton's compiled block recursion, its numpy version and the dense evaluation of S
  compute the same log-derivative: the roots agree to Newton tolerance every way.
"""

from __future__ import annotations

import importlib

import numpy as np

from linear_models.fem import structure_matrices
from linear_models.rotor import glider_system
from physical_description import default_description

hill_mod = importlib.import_module("linear_models.hill")
tracking = importlib.import_module("linear_models.hill_tracking")

SPEEDS = np.linspace(300.0, 2500.0, 400)[:6]
ANISO = 0.95
# The row (zeta, f_dJ) and grid speed where two classes lie within COPY_RTOL x scale: before
# the vector rule, this speed was not certified and went to the dense solve.
ROW = (0.05, 2.0)
CLOSE_SPEED = 3
# Tracked (L per point) vs hill_auto at the same speed: same truncated roots to Newton
# tolerance when both pick the same L, else a truncation difference ~weight^2 <= 3e-5 1/s
# (the RESOLVED_ABS_1_S of tests/test_map_grid.py, measured <= 9e-6 1/s).
RESOLVED_ABS_1_S = 3e-5
# Roots from the block recursion vs the dense evaluation of S: both stop after a Newton step
# <= NEWTON_RTOL x max(Omega, |rho|) (~5e-7 1/s here), and the error left is ~step^2 / gap,
# far below; 1e-9 relative to |rho| covers round-off of the two evaluations.
SAME_ROOTS_RTOL = 1e-9


def _family():
    d = default_description().with_tube(stiffness_factor_z=ANISO).with_damping_ratio(ROW[0]).with_asymmetry_factor(
        ROW[1])
    st = structure_matrices(d)
    return tracking.CoefficientFamily.from_systems([glider_system(d, v, structure=st) for v in SPEEDS])


def _certified_point(fam):
    """Exponents, vectors and spill of the tracked solve at CLOSE_SPEED, seeded by the sweep's previous speed."""
    (row,) = tracking.hill_sweep([fam])
    j = CLOSE_SPEED
    sub = fam.take([j])
    modal = tracking.modal_factors(sub)
    L = int(row.harmonics[j])
    rho, conv, u, spill, _ = tracking._solve_conjugate_half(sub, np.array([0]), modal, row.exponents[j - 1][None, :],
                                                            L, halve=False)
    n2 = rho.size
    return row, rho.reshape(1, n2), u.reshape(1, n2, 2 * L + 1, n2), spill.reshape(1, n2), sub


def test_close_distinct_classes_are_certified_and_agree_with_the_dense_solve():
    fam = _family()
    row, rho, u, spill, sub = _certified_point(fam)
    om = sub.parameter_frequency
    # the point exercises the rule: some pair is closer than COPY_RTOL x scale modulo i Omega
    d = rho[0][None, :] - rho[0][:, None]
    dist = np.abs(d - 1j * om[0] * np.rint(d.imag / om[0]))
    np.fill_diagonal(dist, np.inf)
    scale = max(float(om[0]), float(np.max(np.abs(rho))))
    assert dist.min() <= hill_mod.COPY_RTOL * scale, (dist.min(), hill_mod.COPY_RTOL * scale)
    ok, _ = tracking._certify(rho, u, om, spill=spill)
    assert bool(ok[0]), "two distinct classes close together must not fail the certificate"
    assert bool(row.tracked[CLOSE_SPEED]), "the sweep certified the speed instead of falling back to dense"
    dense = hill_mod.hill_auto(fam.system(CLOSE_SPEED), diagnostics=False).max_real_exponent
    np.testing.assert_allclose(row.max_real_exponent[CLOSE_SPEED], dense, rtol=0, atol=RESOLVED_ABS_1_S,
                               err_msg="tracked (vector copy rule) vs dense robust Hill")


def test_duplicate_root_and_shifted_copy_are_refused():
    fam = _family()
    _, rho, u, spill, sub = _certified_point(fam)
    om = sub.parameter_frequency
    lead = int(np.argmax(rho[0].real))
    other = (lead + 1) % rho.shape[1]
    dup_rho, dup_u = rho.copy(), u.copy()
    dup_rho[0, other], dup_u[0, other] = rho[0, lead], u[0, lead]
    ok, _ = tracking._certify(dup_rho, dup_u, om, spill=spill)
    assert not ok[0], "a root found twice must not certify"
    # a copy rho + i Omega of a heavily damped class (blocks shifted by one, u'_l = u_{l+1})
    # in place of another root, where neither cond U(0) nor the edge weights refuse it, so
    # that only the copy rule can
    cases = []
    for src in np.nonzero(rho[0].real < rho[0].real.max() - tracking.DECISIVE_MARGIN_PER_S)[0]:
        for dst in (q for q in range(rho.shape[1]) if q != src):
            cp_rho, cp_u = rho.copy(), u.copy()
            cp_rho[0, dst] = rho[0, src] + 1j * om[0]
            cp_u[0, dst] = 0.0
            cp_u[0, dst, :-1] = u[0, src, 1:]
            _, edge = tracking._certify(cp_rho, cp_u, om, spill=spill)
            if np.linalg.cond(np.sum(cp_u[0], axis=1).T) < hill_mod.CERTIFY_COND_MAX and edge[0] <= \
                    hill_mod.EDGE_RESOLVED_TOL:
                cases.append((cp_rho, cp_u))
    assert cases, "no copy that only the copy rule decides"
    cp_rho, cp_u = cases[0]
    ok, _ = tracking._certify(cp_rho, cp_u, om, spill=spill)
    assert not ok[0], "a shifted copy of a class (vectors agreeing) must not certify"


def test_compiled_kernel_numpy_recursion_and_dense_solve_find_the_same_roots(monkeypatch):
    fam = _family()
    (row,) = tracking.hill_sweep([fam])
    idx = np.arange(1, len(SPEEDS))
    seeds = row.exponents[idx - 1]  # the previous speed's roots: a few Newton steps from these
    L = int(np.max(row.harmonics))
    kernel = tracking.compiled_kernel()
    assert kernel is not None, "the compiled kernel _rotorstab_hill is not built (pip install .)"
    got = {}
    # all compiled / all numpy block recursion / all dense evaluations of S
    for name, k, first_dense in (("kernel", kernel, 0), ("recursion", None, tracking.NEWTON_MAX_ITER),
                                 ("dense", None, 0)):
        monkeypatch.setattr(tracking, "_KERNEL", k)
        monkeypatch.setattr(tracking, "NEWTON_DENSE_FROM", first_dense)
        tr = tracking.tracked_exponents(fam.take(idx), L, seeds=seeds)
        assert tr.certified.all(), name
        got[name] = tr.exponents
    for name in ("recursion", "dense"):
        np.testing.assert_allclose(got["kernel"], got[name], rtol=SAME_ROOTS_RTOL, atol=0,
                                   err_msg=f"compiled kernel vs {name} evaluation of the Newton function")


def test_a_roots_newton_result_does_not_depend_on_its_batch():
    """One root alone and the same root among others: bit-identical (serial and pooled maps rely on it)."""
    fam = _family()
    (row,) = tracking.hill_sweep([fam])
    L = int(np.max(row.harmonics))
    lam, _, _, ab, _, _ = tracking.modal_factors(fam)
    # every root of speeds 1..5, seeded by the previous speed: most converge in 2-3 steps,
    # so the batch shrinks to a few roots and single roots are evaluated alone at the end
    js = np.arange(1, len(SPEEDS))
    where = np.repeat(js, row.exponents.shape[1])
    seeds = row.exponents[js - 1].ravel()
    together, _ = tracking._newton(fam, where, lam[where], ab[where], seeds, L)
    for k in range(seeds.size):
        alone, _ = tracking._newton(fam, where[k:k + 1], lam[where[k:k + 1]], ab[where[k:k + 1]], seeds[k:k + 1], L)
        assert alone[0] == together[k] or (np.isnan(alone[0]) and np.isnan(together[k])), (k, alone[0], together[k])


def test_the_newton_function_of_a_root_does_not_depend_on_its_batch():
    """The block recursion's log-derivative for each root alone equals its value in a batch, bit for bit."""
    fam = _family()
    (row,) = tracking.hill_sweep([fam])
    lam, _, _, ab, _, _ = tracking.modal_factors(fam)
    js = np.arange(1, len(SPEEDS))
    where = np.repeat(js, row.exponents.shape[1])
    rho = row.exponents[js - 1].ravel()  # off the roots: a generic value of the function
    for L in sorted(set(int(x) for x in row.harmonics)):
        together, _ = tracking.tridiagonal_log_derivative(fam, where, lam[where], ab[where], rho, L)
        alone = np.array([tracking.tridiagonal_log_derivative(fam, where[k:k + 1], lam[where[k:k + 1]],
                                                               ab[where[k:k + 1]], rho[k:k + 1], L)[0][0]
                          for k in range(rho.size)])
        np.testing.assert_array_equal(alone, together, err_msg=f"L = {L}: one root alone vs in a batch")


def test_the_condition_bound_decides_as_the_svd_condition_number():
    """_cond2's 1-norm bounds give the certificate's cond U(0) < CERTIFY_COND_MAX the SVD's outcome."""
    rng = np.random.default_rng(1)
    a = rng.normal(size=(300, 20, 20)) + 1j * rng.normal(size=(300, 20, 20))
    a[:, :, 0] *= 10.0 ** rng.uniform(-12, 0, size=(300, 1))  # condition numbers from ~1e1 to ~1e13
    a[5] = 0.0  # singular
    a[6, 0, 0] = np.nan  # not finite
    a[7, :, 1] = a[7, :, 0]  # two equal columns
    ref = np.array([np.linalg.cond(x) if np.all(np.isfinite(x)) else np.inf for x in a])
    near = (ref > hill_mod.CERTIFY_COND_MAX / 20) & (ref < hill_mod.CERTIFY_COND_MAX * 20)
    assert near.sum() >= 10, "the sample must put matrices on both sides of the limit within the bounds' factor"
    got = tracking._cond2(a)
    np.testing.assert_array_equal(got < hill_mod.CERTIFY_COND_MAX, ref < hill_mod.CERTIFY_COND_MAX,
                                  err_msg="certificate decision from the 1-norm bounds vs the SVD")
    # random matrices have kappa_1 ~ kappa_2; F diag H (F the unitary DFT, H a random unitary)
    # have kappa_1 / kappa_2 ~ 3.7, so a bound factor below n would decide these wrongly
    n = 20
    dft = np.fft.fft(np.eye(n)) / np.sqrt(n)
    h, _ = np.linalg.qr(rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n)))
    b = np.array([dft @ np.diag([1.0] * (n - 1) + [1.0 / c]) @ h
                  for c in hill_mod.CERTIFY_COND_MAX * np.array([0.3, 0.5, 0.9, 1.1, 2.0, 3.5])])
    ref = np.linalg.cond(b)
    np.testing.assert_array_equal(tracking._cond2(b) < hill_mod.CERTIFY_COND_MAX, ref < hill_mod.CERTIFY_COND_MAX,
                                  err_msg="decision for kappa_1 / kappa_2 ~ 3.7 near the limit")
