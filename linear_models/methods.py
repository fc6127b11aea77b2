"""The stability methods by name: one registry instead of string tests in every caller.

A caller that lets the user choose a method (the CLI's ``--method``, a campaign plan's
``[run] method``, :func:`linear_models.stability_map.stability_map`) looks the name up with
:func:`get_method` and asks the :class:`Method` what it can do, instead of comparing the
name with ``"hill"`` or ``"floquet"``:

* :attr:`Method.takes_harmonics` -- the method is a truncation of order L (Hill); for the
  other (Floquet) ``harmonics`` is ignored, as the callers always did.
* :attr:`Method.tracks_over_speed` -- a stability map sweeps it along speed with the
  certified tracked solve (:mod:`linear_models.hill_tracking`) and keeps its exponents.

:meth:`Method.solve` and :meth:`Method.solve_many` call exactly the functions (and with
exactly the arguments) that the callers called before: :func:`~linear_models.floquet.floquet`,
:func:`~linear_models.floquet.floquet_many`, :func:`~linear_models.hill.hill`,
:func:`~linear_models.hill.hill_many` and :func:`~linear_models.hill.hill_auto` (Hill with
``harmonics=None``: L chosen by the edge-weight criterion), so every number is unchanged.
Both return results that satisfy :class:`StabilityResult`.

>>> import numpy as np
>>> from linear_models.periodic import PeriodicSystem
>>> s = PeriodicSystem(2.0, {0: np.eye(1)}, {}, {0: [[1.0]], 1: [[-0.1]]})  # Mathieu a=1, q=0.1
>>> [get_method(name).solve(s, harmonics=6).stability.value for name in sorted(METHODS)]
['unstable', 'unstable']
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence, runtime_checkable

import numpy as np

from .floquet import floquet, floquet_many
from .hill import hill, hill_auto, hill_many
from .periodic import PeriodicSystem
from .stability import Stability

__all__ = ["StabilityResult", "Method", "MethodError", "METHODS", "FLOQUET", "HILL", "get_method"]


class MethodError(ValueError):
    """An unknown stability method name (the message names the value and the choices)."""


@runtime_checkable
class StabilityResult(Protocol):
    """What every method's result of one periodic system has (:class:`~linear_models.floquet.FloquetResult`,
    :class:`~linear_models.hill.HillResult`).

    Attributes
    ----------
    exponents : (2n,) complex characteristic exponents, 1/s (Im defined modulo Omega).
    multipliers : (2n,) complex Floquet multipliers exp(exponent * T).
    max_real_exponent : largest real part of the exponents, 1/s.
    period_s : T, s.
    stability : :func:`linear_models.stability.classify` of (max_real_exponent, period_s).
    """

    exponents: np.ndarray
    multipliers: np.ndarray
    max_real_exponent: float
    period_s: float
    stability: Stability

    def to_dict(self) -> dict: ...


@dataclass(frozen=True)
class Method:
    """A stability method: its name, what it can do, and how it is called.

    Attributes
    ----------
    name : the name users give (``METHODS`` key, CLI ``--method``, JSON ``"method"``).
    takes_harmonics : the method solves a truncation of order L (``harmonics``); False: the
        ``harmonics`` argument is ignored.
    tracks_over_speed : a stability map sweeps its rows along speed with the tracked solve
        and keeps the exponents of every point.
    description : one line for help texts.
    """

    name: str
    takes_harmonics: bool
    tracks_over_speed: bool
    description: str
    _one: Callable[[PeriodicSystem, int | None, bool], StabilityResult] = field(repr=False)
    _many: Callable[[Sequence[PeriodicSystem], int | None, bool], list] = field(repr=False)

    def solve(self, system: PeriodicSystem, *, harmonics: int | None = None,
              diagnostics: bool = True) -> StabilityResult:
        """The method's result for one system.

        Parameters
        ----------
        system : the periodic system.
        harmonics : Hill truncation L, or None to choose it by the edge-weight criterion
            (ignored unless ``takes_harmonics``).
        diagnostics : Hill's Eq. (35) residual (about a third of a point's cost; ignored by Floquet).
        """
        return self._one(system, harmonics, diagnostics)

    def solve_many(self, systems: Sequence[PeriodicSystem], *, harmonics: int | None = None,
                   diagnostics: bool = True) -> list:
        """The method's results for systems of equal size, in their order (vectorised where the method is).

        Parameters as :meth:`solve`; with ``harmonics=None`` Hill chooses L per system.
        """
        return self._many(systems, harmonics, diagnostics)


def _floquet_one(system, harmonics, diagnostics):
    return floquet(system)


def _floquet_many(systems, harmonics, diagnostics):
    return floquet_many(systems)


def _hill_one(system, harmonics, diagnostics):
    if harmonics is None:
        return hill_auto(system, diagnostics=diagnostics)
    if diagnostics:
        return hill(system, harmonics=harmonics)
    return hill_many([system], harmonics=harmonics, diagnostics=False)[0]


def _hill_many(systems, harmonics, diagnostics):
    if harmonics is None:
        return [hill_auto(s, diagnostics=diagnostics) for s in systems]
    return hill_many(systems, harmonics=harmonics, diagnostics=diagnostics)


FLOQUET = Method(name="floquet", takes_harmonics=False, tracks_over_speed=False,
                 description="Floquet multipliers of the monodromy (batched Magnus integrator)",
                 _one=_floquet_one, _many=_floquet_many)
HILL = Method(name="hill", takes_harmonics=True, tracks_over_speed=True,
              description="Hill's hyper-eigenvalue method, truncation L (robust selection)",
              _one=_hill_one, _many=_hill_many)

#: Every stability method by name; ``sorted(METHODS)`` are the CLI's choices.
METHODS: dict[str, Method] = {m.name: m for m in (FLOQUET, HILL)}


def get_method(name: str | Method) -> Method:
    """The :class:`Method` called ``name`` (a :class:`Method` is returned as is).

    Raises
    ------
    MethodError
        If ``name`` is not a key of :data:`METHODS`.
    """
    if isinstance(name, Method):
        return name
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise MethodError(f"method = {name!r}: expected one of {', '.join(repr(k) for k in sorted(METHODS))}") from None
