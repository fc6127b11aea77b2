"""Floquet and Hill on a stiff periodic system whose exponents are known in closed form.

The system is block diagonal:

* a 2-DOF anisotropic oscillator seen from a frame turning at w: y = R(w t) z with z
  obeying the constant-coefficient M z'' + C z' + K z = 0. In y the coefficients are
  periodic (harmonics 0 and 2 w, so Omega_P = 2 w, T = pi / w) and do not commute with
  each other; since R(pi) = -I the multipliers are -exp(lambda T), lambda the
  eigenvalues of the constant z system: the exponents are lambda + i w (mod i Omega_P)
  exactly.
* a scalar overdamped mode y3'' + c y3' + k y3 = 0 with c = 2e4 1/s: roots
  -(c + sqrt(c^2 - 4k)) / 2 ~ -2e4 1/s (its multiplier exp(-6.3e4) is far below the
  smallest double) and k / (that root) ~ -5e-5 1/s.

Every exponent must come back to 1e-6 1/s, finite, with no RuntimeWarning, and the step
count must not be driven by the dead mode (the accuracy rule h rho(A) <= 2.5 on its
-2e4 1/s would ask for 1.1e5 steps per period, above floquet's cap).
"""

from __future__ import annotations

import inspect
import warnings

import numpy as np
import pytest
from scipy import optimize

from linear_models.floquet import floquet
from linear_models.hill import hill_auto
from linear_models.periodic import PeriodicSystem

# The accuracy demand on every exponent, 1/s (the dead one included).
EXPONENT_ATOL = 1e-6
FRAME_RATE = 1.0  # w, rad/s: T = pi s
MASS = np.diag([1.0, 1.5])
DAMPING = np.diag([0.1, 0.3])
STIFFNESS = np.diag([4.0, 9.0])
STIFF_DAMPING, STIFF_STIFFNESS = 2e4, 1.0
# floquet's documented cap of the steps per period (its keyword default).
STEP_CAP = inspect.signature(floquet).parameters["max_steps_per_period"].default

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


def _rotated_fourier(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(X_0, X_1) of R(theta) x R(theta)^T in harmonics of 2 theta, in closed form.

    With c = cos 2 theta, s = sin 2 theta: R x R^T = a0 + c a1 + s a2, a0 = (x + J x J^T) / 2,
    a1 = (x - J x J^T) / 2, a2 = (J x - x J) / 2, and c a1 + s a2 = X_1 e^{2 i theta} + c.c.
    with X_1 = (a1 - i a2) / 2.
    """
    a0 = 0.5 * (x + _J @ x @ _J.T)
    a1 = 0.5 * (x - _J @ x @ _J.T)
    a2 = 0.5 * (_J @ x - x @ _J)
    return a0, 0.5 * (a1 - 1j * a2)


def _block(top: np.ndarray, scalar: float) -> np.ndarray:
    out = np.zeros((3, 3), dtype=complex)
    out[:2, :2] = top
    out[2, 2] = scalar
    return out


def stiff_system() -> PeriodicSystem:
    w = FRAME_RATE
    # z = R^T y, R' = w R J: M z'' + C z' + K z = 0 becomes mz y~'' + cz y~' + kz y~ = 0 rotated by R
    mz = MASS
    cz = DAMPING - 2.0 * w * MASS @ _J
    kz = STIFFNESS - w * DAMPING @ _J - w * w * MASS
    coeffs = {}
    for name, x, scalar in (("mass", mz, 1.0), ("damping", cz, STIFF_DAMPING), ("stiffness", kz, STIFF_STIFFNESS)):
        x0, x1 = _rotated_fourier(x)
        coeffs[name] = {0: _block(x0, scalar).real, 1: _block(x1, 0.0)}
    return PeriodicSystem(2.0 * w, coeffs["mass"], coeffs["damping"], coeffs["stiffness"])


def exact_exponents() -> np.ndarray:
    n = 2
    a = np.zeros((2 * n, 2 * n))
    a[:n, n:] = np.eye(n)
    a[n:, :n] = -np.linalg.solve(MASS, STIFFNESS)
    a[n:, n:] = -np.linalg.solve(MASS, DAMPING)
    rotating = np.linalg.eigvals(a) + 1j * FRAME_RATE  # multiplier -exp(lambda T) = exp((lambda + i w) T)
    fast = -(STIFF_DAMPING + np.sqrt(STIFF_DAMPING**2 - 4.0 * STIFF_STIFFNESS)) / 2.0
    return np.concatenate([rotating, [fast, STIFF_STIFFNESS / fast]])


def _matched_error(got: np.ndarray, want: np.ndarray, om: float) -> np.ndarray:
    """|got - want| per exponent, imaginary parts compared modulo Omega_P, optimal one-to-one matching."""
    d_re = got.real[:, None] - want.real[None, :]
    d_im = np.angle(np.exp(1j * (got.imag[:, None] - want.imag[None, :]) * (2 * np.pi / om))) * om / (2 * np.pi)
    d = np.hypot(d_re, d_im)
    r, c = optimize.linear_sum_assignment(d)
    return d[r, c]


def test_rotating_frame_block_is_truly_periodic():
    s = stiff_system()
    top = s.mass_at(np.array([0.0, 0.3]))[:, :2, :2]
    assert not np.allclose(top[0], top[1]), "the rotated mass must vary in time, else the test is trivial"


@pytest.mark.parametrize("solver", ["floquet", "hill_auto"])
def test_every_exponent_of_a_stiff_system(solver):
    s = stiff_system()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any RuntimeWarning (log of 0, overflow, accuracy) fails
        r = floquet(s) if solver == "floquet" else hill_auto(s)
    ex = np.asarray(r.exponents)
    assert ex.shape == (6,)
    assert np.all(np.isfinite(ex)), f"{solver}: non-finite exponents {ex}"
    err = _matched_error(ex, exact_exponents(), s.parameter_frequency)
    np.testing.assert_allclose(err, 0.0, atol=EXPONENT_ATOL,
                               err_msg=f"{solver}: exponents {ex} vs closed form {exact_exponents()}")
    if solver == "floquet":
        assert r.steps < STEP_CAP, f"{r.steps} steps per period: driven by the dead mode"
        np.testing.assert_allclose(r.max_real_exponent, np.max(exact_exponents().real), atol=EXPONENT_ATOL,
                                   err_msg="leading exponent")
