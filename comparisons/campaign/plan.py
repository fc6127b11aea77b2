"""Campaign plans: which design variants to check, and which jobs run per variant.

A plan is TOML (see :data:`TEMPLATE` and ``rotorstab campaign --template``)::

    base = "my_tube.toml"                 # optional; default: the embedded glider
    [grid]                                # cartesian product of the lists
    "damping.modal_damping_ratio" = [0.01, 0.02]
    "rotor.inertia_asymmetry_kg_m2" = [0.066, 0.132]
    [run]
    speeds_rpm = "LO:HI:N"                # the linear map per variant (or a list of rpm; default
                                          # comparisons.results.defaults.MAP_SPEEDS_SPEC, the operating range)
    mbs_speeds = "band-edges"             # multibody check: "band-edges", a list of rpm, or "none";
                                          # ["band-edges", 300, 2500]: both (validate's sweep, few speeds)

or, instead of ``[grid]``, ``[samples]`` with ``n``, ``seed`` and per key a range
``{ low = 0.9, high = 1.1 }`` or a normal distribution ``{ dist = "normal", mean = 1.0,
std = 0.05 }``, drawn from a scrambled Sobol' design (:class:`scipy.stats.qmc.Sobol`, the
same points for the same seed). Keys whose base value is a whole number
(``tube.elements_per_span``) are rounded to one.

Every variant is built and validated here, before anything runs: a bad key or value
raises :class:`PlanError` naming the variant, the key and the value.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from physical_description import Description, DescriptionError, default_description, load_description
from physical_description.variants import apply_overrides

from linear_models.methods import MethodError, get_method

from comparisons.results.defaults import MAP_SPEEDS_SPEC
from comparisons.harness.validation import SimulationSettings, Tolerances

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised only on 3.10
    import tomli as tomllib

__all__ = ["PlanError", "Variant", "RunSpec", "CampaignPlan", "load_plan", "plan_from_dict", "content_hash",
           "TEMPLATE", "MBS_BAND_EDGES", "MBS_NONE"]

MBS_BAND_EDGES = "band-edges"
MBS_NONE = "none"
_TOP_KEYS = ("base", "grid", "samples", "run")
_RUN_KEYS = ("speeds_rpm", "mbs_speeds", "method", "harmonics", "mbs")
_MBS_KEYS = ("periods", "steps_per_period", "trajectories", "amplitude_m", "seed")
_DISTRIBUTIONS = ("uniform", "normal")


class PlanError(ValueError):
    """A campaign plan is malformed (the message names the plan key or variant and the value)."""


def content_hash(obj: Any) -> str:
    """Stable short hash of a JSON-able object (keys sorted, floats as their shortest repr)."""
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


@dataclass(frozen=True)
class Variant:
    """One design: its index in the plan, the overrides that made it, the validated description.

    ``id`` is the content hash of the description (two plans producing the same design share it).
    """

    index: int
    parameters: Mapping[str, Any]
    description: Description
    id: str


@dataclass(frozen=True)
class RunSpec:
    """What runs per variant.

    speeds_rpm : the linear map's grid, rpm.
    mbs_speeds : ``"band-edges"`` (edges and peak of every unstable band; the least stable
        grid speed if there is none), ``"none"``, explicit speeds in rpm, or ``("band-edges",
        *speeds)``: the band edges and peaks and these speeds (a multibody check at every
        speed of a ``validate``-like sweep, with few uniform speeds). The first form's
        fallback: the least stable
        grid speed if there is none), ``"none"``, or explicit speeds in rpm.
    method, harmonics : linear stability method of the map (a name of
        :data:`linear_models.methods.METHODS`, ``hill`` or ``floquet``) and the
        Hill truncation L (None: chosen per point by the edge-weight criterion).
    simulation, tolerances : the per-speed multibody validation's settings.
    """

    speeds_rpm: tuple[float, ...]
    mbs_speeds: str | tuple[float, ...]
    method: str = "hill"
    harmonics: int | None = None
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    tolerances: Tolerances = field(default_factory=Tolerances)

    def to_dict(self) -> dict:
        return {"speeds_rpm": list(self.speeds_rpm),
                "mbs_speeds": self.mbs_speeds if isinstance(self.mbs_speeds, str) else list(self.mbs_speeds),
                "method": self.method, "harmonics": self.harmonics, "simulation": self.simulation.to_dict(),
                "tolerances": self.tolerances.to_dict()}


@dataclass(frozen=True)
class CampaignPlan:
    """A validated plan: every variant built, the run settings parsed."""

    kind: str
    parameters: tuple[str, ...]
    variants: tuple[Variant, ...]
    run: RunSpec
    base: str
    seed: int | None = None
    source: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "parameters": list(self.parameters), "base": self.base, "seed": self.seed,
                "run": self.run.to_dict(), "n_variants": len(self.variants), "source": dict(self.source)}


def _table(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    t = data.get(key, {})
    if not isinstance(t, Mapping):
        raise PlanError(f"plan [{key}] = {t!r}: expected a table")
    return t


def _limit(name: str) -> int:
    from comparisons.results.limits import LIMITS

    return LIMITS[name]


def _grid(table: Mapping[str, Any]) -> list[dict[str, Any]]:
    if not table:
        raise PlanError("plan [grid]: give at least one dotted key with a list of values")
    axes = []
    for key, values in table.items():
        vals = list(values) if isinstance(values, list) else [values]
        if not vals:
            raise PlanError(f"plan [grid] {key!r} = []: need at least one value")
        axes.append([(key, v) for v in vals])
    size = math.prod(len(a) for a in axes)
    if size > _limit("map_points"):  # every variant maps at least one speed
        raise PlanError(f"plan [grid]: {size} variants, more than the limit of {_limit('map_points')} map points")
    return [dict(combo) for combo in itertools.product(*axes)]


def _whole(x: Any) -> int:
    return isinstance(x, int) and not isinstance(x, bool)


def _number(where: str, spec: Mapping[str, Any], name: str) -> float:
    v = spec.get(name)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise PlanError(f"plan {where}.{name} = {v!r}: expected a finite number")
    return float(v)


def _inverse_cdf(key: str, spec: Any):
    """Map u in [0, 1) to the key's distribution (vectorised)."""
    where = f"[samples] {key!r}"
    if not isinstance(spec, Mapping):
        raise PlanError(f"plan {where} = {spec!r}: expected {{ low = ..., high = ... }} or "
                        "{ dist = \"normal\", mean = ..., std = ... }")
    dist = spec.get("dist", "uniform")
    allowed = {"uniform": {"dist", "low", "high"}, "normal": {"dist", "mean", "std"}}.get(dist)
    if allowed is None:
        raise PlanError(f"plan {where}.dist = {dist!r}: expected one of {', '.join(_DISTRIBUTIONS)}")
    extra = sorted(set(spec) - allowed)
    if extra:
        raise PlanError(f"plan {where}: unknown field {extra[0]!r} for dist = {dist!r} (fields: {sorted(allowed)})")
    if dist == "uniform":
        lo, hi = _number(where, spec, "low"), _number(where, spec, "high")
        if not lo < hi:
            raise PlanError(f"plan {where}: need low < high, got low = {lo!r}, high = {hi!r}")
        return lambda u: lo + u * (hi - lo)
    mean, std = _number(where, spec, "mean"), _number(where, spec, "std")
    if not std > 0:
        raise PlanError(f"plan {where}.std = {std!r}: must be > 0")
    from scipy.stats import norm

    return lambda u: norm.ppf(u, loc=mean, scale=std)


def _samples(table: Mapping[str, Any], base: Description) -> tuple[list[dict[str, Any]], int]:
    from scipy.stats import qmc

    n, seed = table.get("n"), table.get("seed", 0)
    if not _whole(n) or not 1 <= n <= _limit("map_points"):  # every variant maps at least one speed
        raise PlanError(f"plan [samples] n = {n!r}: expected a whole number in [1, {_limit('map_points')}] "
                        "(the limit of map points)")
    if not _whole(seed) or seed < 0:
        raise PlanError(f"plan [samples] seed = {seed!r}: expected a whole number >= 0")
    keys = [k for k in table if k not in ("n", "seed")]
    if not keys:
        raise PlanError("plan [samples]: give at least one dotted key with a range or distribution")
    maps = [_inverse_cdf(k, table[k]) for k in keys]
    # ``seed=`` (not the newer ``rng=``, which draws other points) exists in every scipy >= 1.10
    u = qmc.Sobol(d=len(keys), scramble=True, seed=seed).random(n)
    # the whole-number keys of the base (``[[supports]]`` is a list of tables: none of its fields is whole)
    base_values = {f"{s}.{f}": v for s, t in base.to_dict().items() if isinstance(t, dict) for f, v in t.items()}
    rows = []
    for i in range(n):
        row = {}
        for j, (k, f) in enumerate(zip(keys, maps)):
            x = float(f(u[i, j]))
            row[k] = int(round(x)) if _whole(base_values.get(k)) else x
        rows.append(row)
    return rows, seed


def _speeds(value: Any, key: str) -> tuple[float, ...]:
    from comparisons.results.limits import MIN_PERIODIC_SPEED_RPM, ascending_speeds, parse_speeds

    if isinstance(value, list):
        value = ",".join(repr(float(v)) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
                         for v in value)
    if not isinstance(value, str):
        raise PlanError(f"plan [run] {key} = {value!r}: expected 'LO:HI:N' or a list of rpm")
    try:
        sp = ascending_speeds(parse_speeds(value, f"plan [run] {key}"), f"plan [run] {key} = {value!r}")
    except ValueError as exc:
        raise PlanError(str(exc)) from exc
    if any(s < MIN_PERIODIC_SPEED_RPM for s in sp):
        raise PlanError(f"plan [run] {key} = {value!r}: speeds must be >= {MIN_PERIODIC_SPEED_RPM:g} rpm (the "
                        "periodic model needs a rotating rotor)")
    return tuple(float(s) for s in sp)


def _simulation(table: Mapping[str, Any]) -> SimulationSettings:
    for k in table:
        if k not in _MBS_KEYS:
            raise PlanError(f"plan [run.mbs] unknown key {k!r} = {table[k]!r}; known: {', '.join(_MBS_KEYS)}")
    kw = dict(table)
    if "steps_per_period" in kw:
        kw["steps_per_period"] = tuple(kw["steps_per_period"])
    try:
        return SimulationSettings(**kw)
    except (TypeError, ValueError) as exc:
        raise PlanError(f"plan [run.mbs]: {exc}") from exc


def _run(table: Mapping[str, Any]) -> RunSpec:
    for k in table:
        if k not in _RUN_KEYS:
            raise PlanError(f"plan [run] unknown key {k!r} = {table[k]!r}; known: {', '.join(_RUN_KEYS)}")
    sp = _speeds(table.get("speeds_rpm", MAP_SPEEDS_SPEC), "speeds_rpm")
    mbs = table.get("mbs_speeds", MBS_BAND_EDGES)
    if isinstance(mbs, str):
        if mbs not in (MBS_BAND_EDGES, MBS_NONE):
            raise PlanError(f"plan [run] mbs_speeds = {mbs!r}: expected {MBS_BAND_EDGES!r}, {MBS_NONE!r} or a list of rpm")
    elif isinstance(mbs, list) and MBS_BAND_EDGES in mbs:  # the band edges and these speeds, like validate's sweep
        rest = [v for v in mbs if v != MBS_BAND_EDGES]
        mbs = (MBS_BAND_EDGES,) + (_speeds(rest, "mbs_speeds") if rest else ())
    else:
        mbs = _speeds(mbs, "mbs_speeds")
    method = table.get("method", "hill")
    try:
        get_method(method)
    except MethodError as exc:
        raise PlanError(f"plan [run] {exc}") from exc
    harmonics = table.get("harmonics")
    if harmonics is not None and (not _whole(harmonics) or not 1 <= harmonics <= _limit("harmonics")):
        raise PlanError(f"plan [run] harmonics = {harmonics!r}: expected a whole number in [1, "
                        f"{_limit('harmonics')}]")
    return RunSpec(speeds_rpm=sp, mbs_speeds=mbs, method=method, harmonics=harmonics,
                   simulation=_simulation(_table(table, "mbs")))


def _variant(i: int, params: dict[str, Any], base: Description) -> Variant:
    try:
        d = apply_overrides(base, params, source=f"variant {i}")
    except DescriptionError as exc:
        raise PlanError(f"{exc} (parameters {params!r})") from exc
    return Variant(index=i, parameters=params, description=d, id=content_hash(d.to_dict()))


def _check_size(v: Variant, run: RunSpec) -> None:
    """Refuse a variant whose dense Hill problem would not fit in memory (the CLI's own check)."""
    from comparisons.results.limits import UsageError, check_floquet_size, check_hill_size

    try:
        if get_method(run.method).takes_harmonics:
            check_hill_size(v.description, run.harmonics, option="plan [run] harmonics")
        else:
            check_floquet_size(v.description)
    except UsageError as exc:
        raise PlanError(f"variant {v.index} (parameters {dict(v.parameters)!r}): {exc}") from exc


def plan_from_dict(data: Mapping[str, Any], base_dir: str | Path = ".") -> CampaignPlan:
    """Validate a parsed plan and build every variant (nothing runs)."""
    for k in data:
        if k not in _TOP_KEYS:
            raise PlanError(f"plan: unknown key {k!r}; known: {', '.join(_TOP_KEYS)}")
    base_name = data.get("base")
    if base_name is None:
        base, base_label = default_description(), "<embedded glider>"
    elif isinstance(base_name, str):
        p = Path(base_dir) / base_name
        try:
            base = load_description(p)
        except DescriptionError as exc:
            raise PlanError(f"plan base = {base_name!r}: {exc}") from exc
        base_label = str(p)
    else:
        raise PlanError(f"plan base = {base_name!r}: expected a path to a description TOML")
    if ("grid" in data) == ("samples" in data):
        raise PlanError("plan: give exactly one of [grid] or [samples]")
    seed = None
    if "grid" in data:
        kind, rows = "grid", _grid(_table(data, "grid"))
    else:
        kind = "samples"
        rows, seed = _samples(_table(data, "samples"), base)
    run = _run(_table(data, "run"))
    points = len(rows) * len(run.speeds_rpm)
    if points > _limit("map_points"):
        raise PlanError(f"plan: {len(rows)} variants x {len(run.speeds_rpm)} [run] speeds_rpm = {points} map points, "
                        f"more than the limit {_limit('map_points')}")
    variants = tuple(_variant(i, r, base) for i, r in enumerate(rows))
    for v in variants:
        _check_size(v, run)
    params = tuple(dict.fromkeys(k for r in rows for k in r))
    return CampaignPlan(kind=kind, parameters=params, variants=variants, run=run, base=base_label, seed=seed,
                        source=dict(data))


def load_plan(path: str | Path) -> CampaignPlan:
    """Read and validate a plan TOML file (a relative ``base`` is resolved next to it)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise PlanError(f"cannot read plan {str(p)!r}: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise PlanError(f"plan {str(p)!r} is not a text file (not UTF-8 at byte {exc.start})") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PlanError(f"plan {str(p)!r} is not valid TOML: {exc}") from exc
    return plan_from_dict(data, base_dir=p.parent)


TEMPLATE = '''\
# rotorstab campaign plan: many design variants, each checked like `rotorstab validate`.
# Run it with   rotorstab campaign plan.toml --out campaign-out
# (add --scheduler local or --scheduler tcp://HOST:8786 to run on Dask; re-run to resume).
#
# Keys are dotted keys of the physical description (see `rotorstab init`), quoted;
# one sleeve is addressed by index, e.g. "tube.sleeve_positions_m[1]", one support or tube section
# field by the entry's index, e.g. "supports[1].stiffness_n_m", "tube.sections[0].outer_diameter_m". SI units.

# base = "my_tube.toml"                   # optional; default: the embedded glider

[grid]                                    # cartesian product of the lists (here 2 x 2 = 4 variants)
"damping.modal_damping_ratio" = [0.01, 0.02]
"rotor.inertia_asymmetry_kg_m2" = [0.066, 0.132]

# [samples]                               # ... or a quasi-random (scrambled Sobol') design instead of [grid]
# n = 64                                  # a power of 2 keeps the Sobol' balance properties
# seed = 1                                # same seed, same points
# "tube.stiffness_factor_z" = { low = 0.9, high = 1.1 }
# "damping.modal_damping_ratio" = { dist = "normal", mean = 0.02, std = 0.003 }

[run]
speeds_rpm = "@MAP_SPEEDS_SPEC@"               # linear stability map per variant: LO:HI:N or a list of rpm
mbs_speeds = "band-edges"                 # multibody check: "band-edges" (edges and peak of every band),
                                          # a list of rpm, or "none"
# method = "hill"                         # or "floquet"
# harmonics = 4                           # Hill truncation L (default: chosen per point)

# [run.mbs]                               # the per-speed multibody validation's settings (as `validate`)
# periods = 11
# steps_per_period = [200, 400]
# seed = 1
'''.replace('"@MAP_SPEEDS_SPEC@"', f'"{MAP_SPEEDS_SPEC}"')
