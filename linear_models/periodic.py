"""A general linear second-order system with periodic coefficients.

    M(t) y'' + C(t) y' + K(t) y = 0,     X(t + T) = X(t),  T = 2 pi / Omega,

each coefficient given by its Fourier coefficients for k >= 0 of a *real* system:

    X(t) = X_0 + sum_{k>=1} ( X_k e^{i k Omega t} + conj(X_k) e^{-i k Omega t} ).

This is the contract shared by :func:`linear_models.floquet.floquet` and
:func:`linear_models.hill.hill`; the rotor model builds one, and researchers can
build their own::

    >>> import numpy as np
    >>> from linear_models import PeriodicSystem
    >>> # Mathieu: y'' + (a - 2 q cos 2t) y = 0, Omega = 2 rad/s
    >>> a, q = 1.0, 0.2
    >>> s = PeriodicSystem(2.0, {0: np.eye(1)}, {}, {0: [[a]], 1: [[-q]]})
    >>> s.n_dof, round(s.period_s, 6)
    (1, 3.141593)
    >>> float(s.stiffness_at(0.0)[0, 0])
    0.6
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

__all__ = ["PeriodicSystem", "PeriodicSystemError", "check_batch"]


class PeriodicSystemError(ValueError):
    """A periodic system is malformed (shapes, non-real X_0, singular mass)."""


# X_0 of a real system must be real; imaginary parts below this (relative to the
# largest entry) are treated as round-off and dropped.
_REAL_TOL = 1e-12


def _coeffs(name: str, data: Mapping[int, object] | None, n: int | None) -> tuple[dict[int, np.ndarray], int | None]:
    out: dict[int, np.ndarray] = {}
    if data is None:
        return out, n
    if not isinstance(data, Mapping):
        raise PeriodicSystemError(f"{name}: expected a dict {{k: matrix}} of Fourier coefficients, got {type(data).__name__}")
    for k, v in data.items():
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise PeriodicSystemError(f"{name}: Fourier index {k!r} must be an integer >= 0")
        a = np.asarray(v, dtype=complex)
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise PeriodicSystemError(f"{name}[{k}]: expected a square matrix, got shape {a.shape}")
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise PeriodicSystemError(f"{name}[{k}]: shape {a.shape} does not match n = {n}")
        if not np.all(np.isfinite(a)):
            raise PeriodicSystemError(f"{name}[{k}]: contains non-finite entries")
        out[int(k)] = a
    return out, n


@dataclass(frozen=True)
class PeriodicSystem:
    """Linear periodic second-order system given by Fourier coefficients.

    Parameters
    ----------
    parameter_frequency : Omega, rad/s (> 0); the period is T = 2 pi / Omega.
    mass, damping, stiffness : dicts ``{k: (n, n) array}``, k >= 0; missing entries are zero.
        ``mass[0]`` is required.

    Raises
    ------
    PeriodicSystemError
        On bad shapes, negative indices, complex X_0, Omega <= 0, or a mass matrix
        that is singular at some sampled time.
    """

    parameter_frequency: float
    mass: Mapping[int, np.ndarray]
    damping: Mapping[int, np.ndarray] = field(default_factory=dict)
    stiffness: Mapping[int, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        om = self.parameter_frequency
        if isinstance(om, bool) or not np.isscalar(om) or not np.isfinite(om) or float(om) <= 0.0:
            raise PeriodicSystemError(f"parameter_frequency = {om!r}: must be a finite number > 0 (rad/s)")
        object.__setattr__(self, "parameter_frequency", float(om))
        n = None
        parts = {}
        for name in ("mass", "damping", "stiffness"):
            c, n = _coeffs(name, getattr(self, name), n)
            parts[name] = c
        if 0 not in parts["mass"]:
            raise PeriodicSystemError("mass: the mean coefficient mass[0] is required")
        for name, c in parts.items():
            if 0 in c:
                x0 = c[0]
                scale = max(1.0, float(np.max(np.abs(x0))))
                if np.max(np.abs(x0.imag)) > _REAL_TOL * scale:
                    raise PeriodicSystemError(f"{name}[0] must be real for a real system (max |Im| = {np.max(np.abs(x0.imag)):.3g})")
                c[0] = x0.real.astype(complex)
            object.__setattr__(self, name, c)
        # singularity check of M(t) on a grid over the period
        ts = np.linspace(0.0, self.period_s, 4 * self.max_harmonic + 3, endpoint=False)
        mt = self.mass_at(ts)
        cond = np.linalg.cond(mt)
        if not np.all(np.isfinite(cond)) or np.max(cond) > 1e13:
            i = int(np.argmax(np.where(np.isfinite(cond), cond, np.inf)))
            raise PeriodicSystemError(f"mass matrix M(t) is singular at t = {ts[i]:.6g} s (cond = {cond[i]:.3g})")

    # -- basic properties ---------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.mass[0].shape[0]

    @property
    def period_s(self) -> float:
        """T = 2 pi / Omega, s."""
        return 2.0 * np.pi / self.parameter_frequency

    @property
    def max_harmonic(self) -> int:
        """Largest Fourier index present in any coefficient."""
        return max(max(c) if c else 0 for c in (self.mass, self.damping, self.stiffness))

    @property
    def is_time_invariant(self) -> bool:
        return all(
            np.all(v == 0) for c in (self.mass, self.damping, self.stiffness) for k, v in c.items() if k > 0
        )

    def coefficient(self, which: str, k: int) -> np.ndarray:
        """Fourier coefficient X_k for any integer k (negative: conjugate), zero if absent."""
        c = getattr(self, which)
        n = self.n_dof
        if k >= 0:
            return c.get(k, np.zeros((n, n), dtype=complex))
        return np.conj(c.get(-k, np.zeros((n, n), dtype=complex)))

    # -- evaluation -----------------------------------------------------------------
    def _eval(self, which: str, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        c = getattr(self, which)
        n = self.n_dof
        out = np.zeros(t.shape + (n, n))
        for k, xk in c.items():
            if k == 0:
                out = out + xk.real
            else:
                e = np.exp(1j * k * self.parameter_frequency * t)[..., None, None]
                out = out + 2.0 * np.real(xk * e)
        return out

    def mass_at(self, t) -> np.ndarray:
        """M(t), real, shape ``t.shape + (n, n)``."""
        return self._eval("mass", t)

    def damping_at(self, t) -> np.ndarray:
        """C(t), real, shape ``t.shape + (n, n)``."""
        return self._eval("damping", t)

    def stiffness_at(self, t) -> np.ndarray:
        """K(t), real, shape ``t.shape + (n, n)``."""
        return self._eval("stiffness", t)

    def state_matrix_at(self, t) -> np.ndarray:
        """First-order A(t) with x = [y, y'], x' = A(t) x; shape ``t.shape + (2n, 2n)``."""
        t = np.asarray(t, dtype=float)
        n = self.n_dof
        m = self.mass_at(t)
        rhs = np.concatenate([self.stiffness_at(t), self.damping_at(t)], axis=-1)
        sol = np.linalg.solve(m, rhs)
        a = np.zeros(t.shape + (2 * n, 2 * n))
        a[..., :n, n:] = np.eye(n)
        a[..., n:, :] = -sol
        return a

    def to_dict(self) -> dict:
        """Plain-data form (lists of [re, im]) for baselines and debugging."""

        def enc(c):
            return {str(k): np.stack([v.real, v.imag], axis=-1).tolist() for k, v in sorted(c.items())}

        return {
            "parameter_frequency_rad_s": self.parameter_frequency,
            "n_dof": self.n_dof,
            "mass": enc(self.mass),
            "damping": enc(self.damping),
            "stiffness": enc(self.stiffness),
        }


def check_batch(systems, error: type[ValueError], what: str) -> list[PeriodicSystem]:
    """Validate a batch for a vectorised method: a non-empty sequence of equal-size systems.

    Parameters
    ----------
    systems : the sequence given by the caller.
    error : exception class to raise (the calling method's own, e.g. ``HillError``).
    what : name of the calling function, for the message.
    """
    try:
        sys_list = list(systems)
    except TypeError as exc:
        raise error(f"{what}: expected a sequence of PeriodicSystem, got {type(systems).__name__}") from exc
    if not sys_list:
        raise error(f"{what}: empty sequence of systems, nothing to analyse")
    for i, s in enumerate(sys_list):
        if not isinstance(s, PeriodicSystem):
            raise error(f"{what}: systems[{i}] is a {type(s).__name__}, expected a PeriodicSystem")
    n = sys_list[0].n_dof
    bad = [i for i, s in enumerate(sys_list) if s.n_dof != n]
    if bad:
        raise error(f"{what}: all systems must have the same n_dof = {n} (mixed n_dof); "
                    f"systems[{bad[0]}] has {sys_list[bad[0]].n_dof}")
    return sys_list
