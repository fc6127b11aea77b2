"""Input limits and value checks shared by every entry point (the CLI and campaign plans).

Bad input never reaches the numerics unchecked: each value a user types is parsed here
into a number of the right kind inside stated limits, or a :class:`UsageError` naming the
option and the value is raised (the CLI prints it as one line, exit status 2). The limits
refuse work that would exhaust the machine's memory or run for hours, up front, with the
limit named, instead of starting it.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable

import numpy as np

from physical_description import Description

__all__ = [
    "UsageError",
    "LIMITS",
    "MIN_PERIODIC_SPEED_RPM",
    "SPEED_REASON",
    "MAX_SPEED_RPM",
    "count",
    "finite_float",
    "positive_float",
    "parse_floats",
    "parse_speeds",
    "positive_speeds",
    "ascending_speeds",
    "check_hill_size",
    "check_floquet_size",
]

class UsageError(argparse.ArgumentTypeError, ValueError):
    """Bad command-line value (the message names the option and the value).

    An ``argparse.ArgumentTypeError`` too, so that argparse shows the message (with the reason
    and the limit) when an option's ``type=`` parser raises it, instead of "invalid value".
    """


#: Work and memory limits on what one command may be asked to do. Each is far above what
#: the glider needs and far below what exhausts a 24 GiB / 2-core machine.
LIMITS = {
    # speeds in one map or Campbell sweep (the default has 400; 1e5 is ~2 min of Hill)
    "speeds": 100_000,
    # points of a map (damping x factor x speed)
    "map_points": 200_000,
    # entries of the damping / asymmetry lists
    "list_entries": 1_000,
    # Hill truncation L: the glider converges at L = 2; the edge-weight test asks L <= 6
    "harmonics": 16,
    # dense Hill hyper-matrix, bytes (complex, plus LAPACK workspace ~3x)
    "hill_bytes": 4 * 2**30,
    # Floquet: DOF of the full model (4 elements/span = 46 DOF took 8.6 s per point;
    # the step count grows with the highest natural frequency, ~n^3 cost per step)
    "floquet_dof": 46,
    # multibody runs
    "periods": 2_000,
    "steps_per_period": 20_000,
    "trajectories": 256,
    "workers": 256,
    "modes": 10_000,
}


#: Highest speed any command accepts, rpm: 40x the paper's operating range. Far above it the
#: model (rigid rotor, no centrifugal stiffening, a T_P of 0.3 ms) describes nothing real.
MAX_SPEED_RPM = 100_000.0
#: The periodic model needs omega > 0; below 1 rpm its period exceeds half a minute and the
#: cost of one period's integration is unbounded (``linear_models.rotor`` refuses it too).
MIN_PERIODIC_SPEED_RPM = 1.0
SPEED_REASON = " rpm (the periodic model needs a rotating rotor; T_P = 30/rpm s)"


def _finite(text: str, option: str) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"{option} = {text!r}: expected a number") from exc
    if not math.isfinite(v):
        raise UsageError(f"{option} = {text!r}: expected a finite number")
    return v


def finite_float(option: str) -> Callable[[str], float]:
    """argparse ``type=``: a finite float."""
    return lambda text: _finite(text, option)


def positive_float(option: str, *, allow_zero: bool = False, minimum: float | None = None,
                   reason: str = "", maximum: float | None = None) -> Callable[[str], float]:
    """argparse ``type=``: a finite float > 0 (or >= 0, or >= ``minimum`` with the ``reason``)."""

    def parse(text: str) -> float:
        v = _finite(text, option)
        if minimum is not None and v < minimum:
            raise UsageError(f"{option} = {text!r}: must be >= {minimum:g}{reason}")
        if maximum is not None and v > maximum:
            raise UsageError(f"{option} = {text!r}: must be <= {maximum:g}")
        if v < 0 or (v == 0 and not allow_zero):
            raise UsageError(f"{option} = {text!r}: must be {'>= 0' if allow_zero else '> 0'}")
        return v

    return parse


def count(option: str, low: int, high: int) -> Callable[[str], int]:
    """argparse ``type=``: a whole number in ``[low, high]`` (``high`` is a named limit)."""

    def parse(text: str) -> int:
        try:
            v = int(text, 10)
        except (TypeError, ValueError) as exc:
            raise UsageError(f"{option} = {text!r}: expected a whole number") from exc
        if not low <= v <= high:
            raise UsageError(f"{option} = {text!r}: must be in {low}..{high}")
        return v

    return parse


def parse_floats(text: str, option: str) -> list[float]:
    """Comma-separated finite numbers (at most ``LIMITS['list_entries']``)."""
    parts = [x for x in str(text).split(",") if x.strip()]
    if len(parts) > LIMITS["list_entries"]:
        raise UsageError(f"{option}: {len(parts)} entries, more than the limit {LIMITS['list_entries']}")
    vals = [_finite(x.strip(), option) for x in parts]
    if not vals:
        raise UsageError(f"{option} = {text!r}: expected comma-separated numbers")
    return vals


def parse_speeds(text: str, option: str = "--speeds-rpm") -> np.ndarray:
    """``LO:HI:N`` (N equally spaced, ends included) or a comma list, rpm."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise UsageError(f"{option} = {text!r}: expected LO:HI:N")
        lo, hi = _finite(parts[0], option), _finite(parts[1], option)
        n = count(option, 1, LIMITS["speeds"])(parts[2].strip())
        if hi < lo or (n == 1) != (hi == lo):
            raise UsageError(f"{option} = {text!r}: need LO < HI with N >= 2, or LO = HI with N = 1")
        sp = np.linspace(lo, hi, n)
    else:
        sp = np.array(parse_floats(text, option))
    if np.any(np.abs(sp) > MAX_SPEED_RPM):
        raise UsageError(f"{option} = {text!r}: speeds must be <= {MAX_SPEED_RPM:g} rpm")
    return sp


def positive_speeds(sp: np.ndarray, option: str, minimum_rpm: float = 0.0) -> np.ndarray:
    """Reject speeds <= ``minimum_rpm`` (the periodic model needs omega > 0)."""
    bad = sp[sp <= minimum_rpm] if minimum_rpm > 0 else sp[sp <= 0]
    if bad.size:
        need = f">= {minimum_rpm:g}" if minimum_rpm > 0 else "> 0"
        raise UsageError(f"{option}: speed {float(bad[0])!r} rpm must be {need}")
    return sp


def ascending_speeds(sp: np.ndarray, option: str) -> np.ndarray:
    """Reject a speed list that is not strictly increasing (a map and its bands need an ordered axis)."""
    bad = np.nonzero(np.diff(sp) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise UsageError(f"{option}: speeds must be strictly increasing, got {float(sp[i])!r} then "
                         f"{float(sp[i + 1])!r} rpm")
    return sp


def check_hill_size(desc: Description, harmonics: int | None, option: str = "--harmonics") -> None:
    """Refuse a dense Hill problem that would not fit in ``LIMITS['hill_bytes']``.

    ``harmonics=None`` (chosen per point) is checked at the largest L the criterion may pick.
    """
    from linear_models.fem import build_dof_map
    from linear_models.hill import HARMONICS_LADDER

    if harmonics is None:
        harmonics = max(HARMONICS_LADDER)
    n = build_dof_map(desc).n_dof
    size = (2 * harmonics + 1) * 2 * n
    need = 3 * 16 * size * size
    if need > LIMITS["hill_bytes"]:
        raise UsageError(
            f"{option} = {harmonics} with tube.elements_per_span = {desc.tube.elements_per_span} ({n} DOF): "
            f"the Hill hyper-matrix of size {size} needs ~{need / 2**30:.1f} GiB, above the limit "
            f"{LIMITS['hill_bytes'] / 2**30:.0f} GiB; use fewer elements or a smaller L")


def check_floquet_size(desc: Description) -> None:
    """Refuse a full-model Floquet run on meshes where it would take hours."""
    from linear_models.fem import build_dof_map

    n = build_dof_map(desc).n_dof
    if n > LIMITS["floquet_dof"]:
        raise UsageError(
            f"--method floquet with tube.elements_per_span = {desc.tube.elements_per_span} ({n} DOF): above "
            f"the limit of {LIMITS['floquet_dof']} DOF for the full model (the step count grows with the highest "
            "natural frequency); use --method hill or --modes-per-plane")
    if desc.has_elastic_supports:  # a stiff spring puts a support mode arbitrarily high
        import numpy as np

        from linear_models.fem import structure_matrices

        s = structure_matrices(desc)
        f_max = float(np.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(s.mass, s.stiffness)).real)) / (2 * np.pi))
        if f_max > FLOQUET_MAX_FREQUENCY_HZ:
            raise UsageError(
                f"--method floquet with elastic [[supports]]: the highest natural frequency {f_max:.3g} Hz is above "
                f"{FLOQUET_MAX_FREQUENCY_HZ:g} Hz, where the full model's Floquet solve overflows (stiffer support "
                "springs); use --method hill (solved on the modal basis, linear_models.mesh_policy.is_fine)")


#: Highest natural frequency of a structure on elastic supports for a full-model Floquet solve, Hz.
#: Measured on the glider with three elastic sleeves (100 N s/m each, zeta 2 %): the solve converges with
#: f_max = 1.15e4 Hz (1e9 N/m) at 100, 300 and 1300 rpm, 2.0e4 Hz (3e9 N/m) at 300, 1300 and 2500 rpm and
#: 2.6e4 Hz (5e9 N/m) at 1300 rpm in 0.1-8 s; at 3.6e4 Hz (1e10 N/m) it overflows at 1300 rpm. Rubber
#: mounts (2e6 N/m: 672 Hz, 0.1 s) are far below.
FLOQUET_MAX_FREQUENCY_HZ = 2.0e4
