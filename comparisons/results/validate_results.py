"""The ``validate`` results payload as types that write and read themselves.

``results.json`` (written by :mod:`comparisons.harness.validate`) is a :class:`ValidateResults`;
its per-speed entries are :class:`SpeedPoint`; the attached ``beam_check.json`` and
``forced.json`` are :class:`BeamCheckRecord` and :class:`ForcedRecord`. Every type has
``to_dict()`` (the JSON object, keys in the order written) and ``from_dict(d)``, which raises
:class:`~comparisons.results.schema.SchemaError` naming the key path of a missing or malformed
key. ``from_dict(x.to_dict()) == x`` and ``from_dict(d).to_dict() == d``: a stored file reads
back to the object that wrote it, and writing it again gives the same JSON.

The JSON Schema document (``schemas/rotorstab.schema.json``) declares the same objects
(``SCHEMA_DEF`` of each type names its ``$defs`` entry); ``tests/test_results_types.py``
checks that the keys of every type and of its schema definition are the same, so the two
cannot drift apart.

A key the payload may leave out is a field whose value is :data:`ABSENT` when it is not there
(``to_dict`` does not write it); a key that is present but JSON ``null`` is ``None``. Parts
that are only drawn (the map, the Campbell curves, the mode shapes) are kept as the JSON data
they are; the keys the report and the figures read are typed fields.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from comparisons.results.payload_fields import (ABSENT, KeyPath, bands, boolean, fail, held, held_list, integer,
                                                mapping, number, numbers, optional, pairs, required, string,
                                                strings)
from comparisons.results.schema import SCHEMA
from comparisons.results.verdict_words import AGREE, FORCED_VERDICTS, NOT_RESOLVED, POINT_VERDICTS

__all__ = ["ABSENT", "VALIDATE_KIND", "HillBlock", "FloquetBlock", "IdentifiedBlock", "MatchedPair", "PointSettings",
           "SpeedPoint", "ValidateSettings", "ValidateTolerances", "ValidateSummary", "MultiplierSet", "MapRecord",
           "CampbellRecord", "TimeHistory", "StepConvergence", "Mutation", "BeamSpeedCheck", "BeamCheckRecord",
           "ForcedRecord", "ValidateResults", "PAYLOAD_TYPES"]

#: ``kind`` of the validate results payload (its ``schema`` is :data:`comparisons.results.schema.SCHEMA`).
VALIDATE_KIND = "validate"


def _known(d: Mapping[str, Any], keys: tuple[str, ...], path: KeyPath) -> None:
    """An unknown key is an error: a type that silently dropped it would not write it back."""
    extra = [k for k in d if k not in keys]
    if extra:
        raise fail(path + (extra[0],), f"unknown key (known: {', '.join(keys)})")


def _put(out: dict, key: str, value: Any) -> None:
    """``out[key] = value`` unless the value is :data:`ABSENT`."""
    if value is not ABSENT:
        out[key] = value


def _opt(d: Mapping[str, Any], key: str, path: KeyPath, read) -> Any:
    """``read(d[key], path/key)``, or :data:`ABSENT` when the key is not there."""
    v = optional(d, key)
    return ABSENT if v is ABSENT else read(v, path + (key,))


def _get(d: Mapping[str, Any], key: str, path: KeyPath, read) -> Any:
    """``read(d[key], path/key)``; a missing key is a :class:`SchemaError`."""
    return read(required(d, key, path), path + (key,))


def _written(fields: dict[str, Any]) -> dict[str, Any]:
    """``fields`` without the :data:`ABSENT` ones, lists and dicts copied."""
    return {k: (list(v) if isinstance(v, list) else dict(v) if isinstance(v, dict) else v)
            for k, v in fields.items() if v is not ABSENT}


def _nullable(read):
    return lambda v, p: None if v is None else read(v, p)


def _num_or_null(v: Any, p: KeyPath) -> int | float | None:
    return number(v, p, null=True)


def _bool_or_null(v: Any, p: KeyPath) -> bool | None:
    return boolean(v, p, null=True)


def _int_or_null(v: Any, p: KeyPath) -> int | None:
    return integer(v, p, null=True)




def _point_verdict(v: Any, p: KeyPath) -> str:
    if string(v, p) not in POINT_VERDICTS:
        raise fail(p, f"expected one of {POINT_VERDICTS}, got {v!r:.40}")
    return v


def _ints(v: Any, p: KeyPath) -> list:
    return [integer(x, p + (i,)) for i, x in enumerate(held_list(v, p))]


def _same_length(d: Mapping[str, Any], keys: tuple[str, ...], path: KeyPath) -> None:
    """The lists ``d[k]`` of ``keys`` are one sample each (the JSON Schema cannot say so)."""
    n = len(d[keys[0]])
    for k in keys[1:]:
        if len(d[k]) != n:
            raise fail(path + (k,), f"expected {n} entries (one per entry of {keys[0]}), got {len(d[k])}")


# ---------------------------------------------------------------------------- per speed
@dataclass(frozen=True)
class HillBlock:
    """Hill's exponents at one speed (1/s), the leading one, the edge weight and the truncation L used.

    ``harmonics`` is :data:`ABSENT` in files written before the truncation was chosen per speed.
    """

    SCHEMA_DEF: ClassVar[str] = "hill_block"
    KEYS: ClassVar[tuple[str, ...]] = ("exponents_1_s", "max_real_exponent", "max_edge_weight", "harmonics")

    exponents_1_s: list
    max_real_exponent: float | None
    max_edge_weight: float | None
    harmonics: int | None | Any = ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> HillBlock:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(exponents_1_s=_get(d, "exponents_1_s", path, pairs),
                   max_real_exponent=_get(d, "max_real_exponent", path, _num_or_null),
                   max_edge_weight=_get(d, "max_edge_weight", path, _num_or_null),
                   harmonics=_opt(d, "harmonics", path, _int_or_null))

    def to_dict(self) -> dict:
        return {"exponents_1_s": [list(z) for z in self.exponents_1_s], "max_real_exponent": self.max_real_exponent,
                "max_edge_weight": self.max_edge_weight, **_written({"harmonics": self.harmonics})}


@dataclass(frozen=True)
class FloquetBlock:
    """Floquet's exponents (1/s) and multipliers at one speed, the leading exponent and max |mu|."""

    SCHEMA_DEF: ClassVar[str] = "floquet_block"
    KEYS: ClassVar[tuple[str, ...]] = ("exponents_1_s", "multipliers", "max_real_exponent", "max_multiplier_modulus")

    exponents_1_s: list
    multipliers: list
    max_real_exponent: float | None
    max_multiplier_modulus: float | None

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> FloquetBlock:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(exponents_1_s=_get(d, "exponents_1_s", path, pairs),
                   multipliers=_get(d, "multipliers", path, pairs),
                   max_real_exponent=_get(d, "max_real_exponent", path, _num_or_null),
                   max_multiplier_modulus=_get(d, "max_multiplier_modulus", path, _num_or_null))

    def to_dict(self) -> dict:
        return {"exponents_1_s": [list(z) for z in self.exponents_1_s],
                "multipliers": [list(z) for z in self.multipliers],
                "max_real_exponent": self.max_real_exponent, "max_multiplier_modulus": self.max_multiplier_modulus}


@dataclass(frozen=True)
class IdentifiedBlock:
    """Exponents identified from the multibody response (``comparisons.harness.validation.Identified``).

    ``modes`` (full-state DMD eigenvectors, one ``[re, im]`` list per exponent) and
    ``as_measured`` (a sensor-only identification files written before the spin test's
    periodic identification still carry; it is no longer written, see ``docs/spintest.md``)
    are kept as data; they are only drawn or listed. ``steps_per_period`` and
    ``leading_by_steps_1_s`` are :data:`ABSENT` in files written before the step screening
    (always the fixed pair then); ``as_measured`` is :data:`ABSENT` in files written since;
    ``mode_error_estimates`` (1 - MAC of each mode shape) is :data:`ABSENT` in files written before it.
    """

    SCHEMA_DEF: ClassVar[str] = "identified_block"
    KEYS: ClassVar[tuple[str, ...]] = ("modes", "exponents_1_s", "exponents_h1_1_s", "exponents_h2_1_s",
                                       "max_real_exponent", "error_estimate", "error_estimates", "model_order",
                                       "residual", "as_measured", "steps_per_period", "leading_by_steps_1_s",
                                       "mode_error_estimates")

    modes: list | None
    exponents_1_s: list
    exponents_h1_1_s: list
    exponents_h2_1_s: list
    max_real_exponent: float | None
    error_estimate: float | None
    error_estimates: list
    model_order: int
    residual: float | None
    steps_per_period: list | None | Any = ABSENT
    leading_by_steps_1_s: dict | None | Any = ABSENT
    as_measured: dict | None | Any = ABSENT
    mode_error_estimates: list | None | Any = ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> IdentifiedBlock:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)

        def modes(v, p):
            return [pairs(col, p + (i,)) for i, col in enumerate(held_list(v, p))]

        def by_steps(v, p):
            v = held(v, p)
            for k, x in v.items():
                number(x, p + (k,))
            return v

        return cls(modes=_get(d, "modes", path, _nullable(modes)),
                   exponents_1_s=_get(d, "exponents_1_s", path, pairs),
                   exponents_h1_1_s=_get(d, "exponents_h1_1_s", path, pairs),
                   exponents_h2_1_s=_get(d, "exponents_h2_1_s", path, pairs),
                   max_real_exponent=_get(d, "max_real_exponent", path, _num_or_null),
                   error_estimate=_get(d, "error_estimate", path, _num_or_null),
                   error_estimates=_get(d, "error_estimates", path, lambda v, p: numbers(v, p, null=True)),
                   model_order=_get(d, "model_order", path, integer),
                   residual=_get(d, "residual", path, _num_or_null),
                   as_measured=_opt(d, "as_measured", path, _nullable(held)),
                   steps_per_period=_opt(d, "steps_per_period", path, _nullable(_ints)),
                   leading_by_steps_1_s=_opt(d, "leading_by_steps_1_s", path, _nullable(by_steps)),
                   mode_error_estimates=_opt(d, "mode_error_estimates", path,
                                             _nullable(lambda v, p: numbers(v, p, null=True))))

    def to_dict(self) -> dict:
        return {"modes": [[list(z) for z in col] for col in self.modes] if self.modes is not None else None,
                "exponents_1_s": [list(z) for z in self.exponents_1_s],
                "exponents_h1_1_s": [list(z) for z in self.exponents_h1_1_s],
                "exponents_h2_1_s": [list(z) for z in self.exponents_h2_1_s],
                "max_real_exponent": self.max_real_exponent, "error_estimate": self.error_estimate,
                "error_estimates": list(self.error_estimates), "model_order": self.model_order,
                "residual": self.residual,
                **_written({"as_measured": held(self.as_measured, ()) if isinstance(self.as_measured, dict)
                            else self.as_measured,
                            "steps_per_period": self.steps_per_period,
                            "leading_by_steps_1_s": self.leading_by_steps_1_s,
                            "mode_error_estimates": self.mode_error_estimates})}


@dataclass(frozen=True)
class MatchedPair:
    """One predicted (Floquet) exponent matched to an identified one, 1/s, with its MAC and whether it was judged.

    ``error_estimate_1_s`` is the identified exponent's error estimate and ``resolved``
    (judged pairs only) whether it is within the tolerance the pair is judged with; both
    are :data:`ABSENT` in files written before the verdict knew "not resolved".
    ``mode_error_estimate`` (the mode shape's estimated 1 - MAC) and ``mode_resolved`` (judged
    pairs whose exponent is judged only) are :data:`ABSENT` in files written before them.
    """

    SCHEMA_DEF: ClassVar[str] = "matched_pair"
    KEYS: ClassVar[tuple[str, ...]] = ("predicted", "identified", "delta_re_1_s", "judged", "mac",
                                       "error_estimate_1_s", "resolved", "mode_error_estimate", "mode_resolved")

    predicted: list
    identified: list
    delta_re_1_s: float | None
    judged: bool
    mac: float | None | Any = ABSENT
    error_estimate_1_s: float | None | Any = ABSENT
    resolved: bool | Any = ABSENT
    mode_error_estimate: float | None | Any = ABSENT
    mode_resolved: bool | Any = ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> MatchedPair:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)

        def one(v, p):
            (z,) = pairs([v], p)
            return z

        return cls(predicted=_get(d, "predicted", path, one), identified=_get(d, "identified", path, one),
                   delta_re_1_s=_get(d, "delta_re_1_s", path, _num_or_null),
                   judged=_get(d, "judged", path, boolean), mac=_opt(d, "mac", path, _num_or_null),
                   error_estimate_1_s=_opt(d, "error_estimate_1_s", path, _num_or_null),
                   resolved=_opt(d, "resolved", path, boolean),
                   mode_error_estimate=_opt(d, "mode_error_estimate", path, _num_or_null),
                   mode_resolved=_opt(d, "mode_resolved", path, boolean))

    def to_dict(self) -> dict:
        out = {"predicted": list(self.predicted), "identified": list(self.identified),
               "delta_re_1_s": self.delta_re_1_s, "judged": self.judged}
        _put(out, "mac", self.mac)
        _put(out, "error_estimate_1_s", self.error_estimate_1_s)
        _put(out, "resolved", self.resolved)
        _put(out, "mode_error_estimate", self.mode_error_estimate)
        _put(out, "mode_resolved", self.mode_resolved)
        return out


@dataclass(frozen=True)
class PointSettings:
    """The time integration of one speed: steps (s and per T_P), periods, duration, amplitude, runs, wall time.

    ``steps_per_period`` is :data:`ABSENT` in files written before the step screening;
    ``resolve_rad_s`` (the fastest mode the step resolves), ``steps_per_mode_cycle`` (the
    coarse step's steps per cycle of it, null without one) and ``check_steps_per_period``
    (the third step that checked the pair, null if not needed) in files written before the
    step was chosen from the judged modes. ``observed_modes_per_plane``,
    ``observed_top_rad_s`` (the highest rest frequency of the modal basis the runs were
    observed through, rad/s) and ``transient_periods`` (periods left out at the start of every
    run) are there only where a fine mesh was observed through a modal basis (absent: every state).
    ``mbs_tube_modes`` and ``mbs_tube_cutoff_rad_s`` (the fixed-interface modes of the
    Craig-Bampton multibody tube and their cutoff, rad/s) are there only where the runs were
    made on that tube (absent: the full fem tube).
    """

    SCHEMA_DEF: ClassVar[str] = "point_settings"
    KEYS: ClassVar[tuple[str, ...]] = ("step_s", "steps_per_period", "periods", "duration_s", "amplitude_m",
                                       "trajectories", "max_amplitude_m", "richardson_order", "wall_time_s",
                                       "resolve_rad_s", "steps_per_mode_cycle", "check_steps_per_period",
                                       "observed_modes_per_plane", "observed_top_rad_s", "transient_periods",
                                       "mbs_tube_modes", "mbs_tube_cutoff_rad_s")

    step_s: list
    periods: int
    duration_s: float
    amplitude_m: float
    trajectories: int
    max_amplitude_m: float | None
    richardson_order: int
    wall_time_s: float
    steps_per_period: list | Any = ABSENT
    resolve_rad_s: float | Any = ABSENT
    steps_per_mode_cycle: float | None | Any = ABSENT
    check_steps_per_period: int | None | Any = ABSENT
    observed_modes_per_plane: int | Any = ABSENT
    observed_top_rad_s: float | Any = ABSENT
    transient_periods: int | Any = ABSENT
    mbs_tube_modes: int | Any = ABSENT
    mbs_tube_cutoff_rad_s: float | Any = ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> PointSettings:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(step_s=_get(d, "step_s", path, numbers), steps_per_period=_opt(d, "steps_per_period", path, _ints),
                   periods=_get(d, "periods", path, integer), duration_s=_get(d, "duration_s", path, number),
                   amplitude_m=_get(d, "amplitude_m", path, number),
                   trajectories=_get(d, "trajectories", path, integer),
                   max_amplitude_m=_get(d, "max_amplitude_m", path, _num_or_null),
                   richardson_order=_get(d, "richardson_order", path, integer),
                   wall_time_s=_get(d, "wall_time_s", path, number),
                   resolve_rad_s=_opt(d, "resolve_rad_s", path, number),
                   steps_per_mode_cycle=_opt(d, "steps_per_mode_cycle", path, _num_or_null),
                   check_steps_per_period=_opt(d, "check_steps_per_period", path, _int_or_null),
                   observed_modes_per_plane=_opt(d, "observed_modes_per_plane", path, integer),
                   observed_top_rad_s=_opt(d, "observed_top_rad_s", path, number),
                   transient_periods=_opt(d, "transient_periods", path, integer),
                   mbs_tube_modes=_opt(d, "mbs_tube_modes", path, integer),
                   mbs_tube_cutoff_rad_s=_opt(d, "mbs_tube_cutoff_rad_s", path, number))

    def to_dict(self) -> dict:
        out = {"step_s": list(self.step_s)}
        _put(out, "steps_per_period", list(self.steps_per_period) if self.steps_per_period is not ABSENT else ABSENT)
        out.update({k: getattr(self, k) for k in self.KEYS[2:9]})
        for k in self.KEYS[9:]:
            _put(out, k, getattr(self, k))
        return out


@dataclass(frozen=True)
class SpeedPoint:
    """One speed of the sweep: prediction, identification and the harness's verdict.

    ``status`` is ``"ok"`` or ``"failed"`` (then ``message`` says why and the parts not
    reached are :data:`ABSENT`; ``traceback`` the failure's). ``verdict`` is the harness's
    (``comparisons.harness.validation.compare``): one of
    :data:`~comparisons.results.verdict_words.POINT_VERDICTS`; the report shows it as is.
    ``tolerances`` (the limits and judged window the point was judged with), ``n_judged`` and
    ``n_not_resolved`` (judged exponents, and those whose error estimate exceeds their
    tolerance) are :data:`ABSENT` in files written before the verdict knew "not resolved".
    ``reduction_modes_per_plane`` and ``reduction_error_1_s`` (the modal basis the linear
    prediction was solved on where the mesh is fine, and its error estimate on max Re rho, 1/s)
    are there only for a fine mesh.
    """

    SCHEMA_DEF: ClassVar[str] = "speed_point"
    KEYS: ClassVar[tuple[str, ...]] = ("speed_rpm", "status", "message", "hill", "floquet",
                                       "reduction_modes_per_plane", "reduction_error_1_s", "identified",
                                       "tolerances", "n_judged", "n_not_resolved",
                                       "leading_delta_re_1_s", "max_window_delta_re_1_s", "min_mac", "matched",
                                       "predicted_stable", "identified_stable", "verdict", "reasons",
                                       "as_measured_delta_re_1_s", "settings", "traceback", "warnings", "run_hash")
    #: Keys an ``ok`` point must hold (a failed point needs only speed, status and message).
    OK_REQUIRED: ClassVar[tuple[str, ...]] = ("hill", "floquet", "identified", "leading_delta_re_1_s", "verdict")

    speed_rpm: float
    status: str
    message: str
    verdict: str | Any = ABSENT
    hill: HillBlock | Any = ABSENT
    floquet: FloquetBlock | Any = ABSENT
    identified: IdentifiedBlock | Any = ABSENT
    leading_delta_re_1_s: float | None | Any = ABSENT
    max_window_delta_re_1_s: float | None | Any = ABSENT
    min_mac: float | None | Any = ABSENT
    matched: tuple[MatchedPair, ...] | Any = ABSENT
    predicted_stable: bool | None | Any = ABSENT
    identified_stable: bool | None | Any = ABSENT
    reasons: tuple[str, ...] | Any = ABSENT
    as_measured_delta_re_1_s: float | None | Any = ABSENT
    settings: PointSettings | Any = ABSENT
    warnings: tuple[str, ...] | Any = ABSENT
    run_hash: str | Any = ABSENT
    tolerances: ValidateTolerances | Any = ABSENT
    n_judged: int | Any = ABSENT
    n_not_resolved: int | Any = ABSENT
    traceback: str | Any = ABSENT
    reduction_modes_per_plane: int | Any = ABSENT
    reduction_error_1_s: float | None | Any = ABSENT

    @property
    def ok(self) -> bool:
        """True when the point was computed (``status == "ok"``)."""
        return self.status == "ok"

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> SpeedPoint:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        status = _get(d, "status", path, string)
        if status not in ("ok", "failed"):
            raise fail(path + ("status",), f"expected 'ok' or 'failed', got {status!r}")
        if status == "ok":
            for k in cls.OK_REQUIRED:
                required(d, k, path)
        return cls(
            speed_rpm=_get(d, "speed_rpm", path, number), status=status, message=_get(d, "message", path, string),
            verdict=_opt(d, "verdict", path, _point_verdict),
            hill=_opt(d, "hill", path, HillBlock.from_dict), floquet=_opt(d, "floquet", path, FloquetBlock.from_dict),
            reduction_modes_per_plane=_opt(d, "reduction_modes_per_plane", path, integer),
            reduction_error_1_s=_opt(d, "reduction_error_1_s", path, _num_or_null),
            identified=_opt(d, "identified", path, IdentifiedBlock.from_dict),
            tolerances=_opt(d, "tolerances", path, ValidateTolerances.from_dict),
            n_judged=_opt(d, "n_judged", path, integer), n_not_resolved=_opt(d, "n_not_resolved", path, integer),
            leading_delta_re_1_s=_opt(d, "leading_delta_re_1_s", path, _num_or_null),
            max_window_delta_re_1_s=_opt(d, "max_window_delta_re_1_s", path, _num_or_null),
            min_mac=_opt(d, "min_mac", path, _num_or_null),
            matched=_opt(d, "matched", path, lambda v, p: tuple(MatchedPair.from_dict(m, p + (i,))
                                                                for i, m in enumerate(held_list(v, p)))),
            predicted_stable=_opt(d, "predicted_stable", path, _bool_or_null),
            identified_stable=_opt(d, "identified_stable", path, _bool_or_null),
            reasons=_opt(d, "reasons", path, lambda v, p: tuple(strings(v, p))),
            as_measured_delta_re_1_s=_opt(d, "as_measured_delta_re_1_s", path, _num_or_null),
            settings=_opt(d, "settings", path, PointSettings.from_dict),
            traceback=_opt(d, "traceback", path, string),
            warnings=_opt(d, "warnings", path, lambda v, p: tuple(strings(v, p))),
            run_hash=_opt(d, "run_hash", path, string))

    def to_dict(self) -> dict:
        """The entry as :func:`comparisons.harness.validation.validate_speed` and the sweep write it."""
        out: dict[str, Any] = {"speed_rpm": self.speed_rpm, "status": self.status, "message": self.message}
        for k in ("hill", "floquet", "identified"):
            if k == "identified":
                _put(out, "reduction_modes_per_plane", self.reduction_modes_per_plane)
                _put(out, "reduction_error_1_s", self.reduction_error_1_s)
            v = getattr(self, k)
            _put(out, k, v.to_dict() if v is not ABSENT else ABSENT)
        _put(out, "tolerances", self.tolerances.to_dict() if self.tolerances is not ABSENT else ABSENT)
        _put(out, "n_judged", self.n_judged)
        _put(out, "n_not_resolved", self.n_not_resolved)
        _put(out, "leading_delta_re_1_s", self.leading_delta_re_1_s)
        _put(out, "max_window_delta_re_1_s", self.max_window_delta_re_1_s)
        _put(out, "min_mac", self.min_mac)
        _put(out, "matched", [m.to_dict() for m in self.matched] if self.matched is not ABSENT else ABSENT)
        _put(out, "predicted_stable", self.predicted_stable)
        _put(out, "identified_stable", self.identified_stable)
        _put(out, "verdict", self.verdict)
        _put(out, "reasons", list(self.reasons) if self.reasons is not ABSENT else ABSENT)
        _put(out, "as_measured_delta_re_1_s", self.as_measured_delta_re_1_s)
        _put(out, "settings", self.settings.to_dict() if self.settings is not ABSENT else ABSENT)
        _put(out, "traceback", self.traceback)
        _put(out, "warnings", list(self.warnings) if self.warnings is not ABSENT else ABSENT)
        _put(out, "run_hash", self.run_hash)
        return out


# ---------------------------------------------------------------------------- job level
@dataclass(frozen=True)
class ValidateSettings:
    """The job's settings: ``SimulationSettings.to_dict()`` plus harmonics, workers and the method texts.

    ``screen_margin_1_s`` is :data:`ABSENT` in files written before the step screening.
    """

    SCHEMA_DEF: ClassVar[str] = "validate_settings"
    KEYS: ClassVar[tuple[str, ...]] = ("periods", "steps_per_period", "trajectories", "amplitude_m", "seed",
                                       "screen_margin_1_s", "harmonics", "workers", "integrator", "identification",
                                       "reused_points")

    periods: int
    steps_per_period: list
    trajectories: int | None
    amplitude_m: float
    seed: int
    harmonics: int | None
    workers: int
    integrator: str
    identification: str
    reused_points: int
    screen_margin_1_s: float | None | Any = ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> ValidateSettings:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(periods=_get(d, "periods", path, integer), steps_per_period=_get(d, "steps_per_period", path, _ints),
                   trajectories=_get(d, "trajectories", path, _int_or_null),
                   amplitude_m=_get(d, "amplitude_m", path, number), seed=_get(d, "seed", path, integer),
                   screen_margin_1_s=_opt(d, "screen_margin_1_s", path, _num_or_null),
                   harmonics=_get(d, "harmonics", path, _int_or_null), workers=_get(d, "workers", path, integer),
                   integrator=_get(d, "integrator", path, string),
                   identification=_get(d, "identification", path, string),
                   reused_points=_get(d, "reused_points", path, integer))

    def to_dict(self) -> dict:
        out: dict[str, Any] = {}
        for k in self.KEYS:
            v = getattr(self, k)
            _put(out, k, list(v) if isinstance(v, list) else v)
        return out


@dataclass(frozen=True)
class ValidateTolerances:
    """The acceptance limits the verdicts were made with (``comparisons.harness.validation.Tolerances``)."""

    SCHEMA_DEF: ClassVar[str] = "validate_tolerances"
    KEYS: ClassVar[tuple[str, ...]] = ("leading_exponent_1_s", "exponent_1_s", "exponent_window_1_s", "marginal_1_s",
                                       "mode_mac_min")

    leading_exponent_1_s: float
    exponent_1_s: float
    exponent_window_1_s: float
    marginal_1_s: float
    mode_mac_min: float

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> ValidateTolerances:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(**{k: _get(d, k, path, number) for k in cls.KEYS})

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ValidateSummary:
    """The job's verdict (``"confirmed"`` when every speed agrees) and its counts.

    ``n_not_resolved`` counts the speeds whose verdict is "not resolved" (nothing judged
    disagrees there, but the identification could not resolve every judged exponent within
    its tolerance): they are not agreements, so the job is then not confirmed, and the
    verdict line says how many. :data:`ABSENT` in files written before that verdict existed.
    """

    SCHEMA_DEF: ClassVar[str] = "validate_summary_block"
    KEYS: ClassVar[tuple[str, ...]] = ("verdict", "n_speeds", "n_failed", "n_agree", "max_leading_delta_1_s",
                                       "n_not_resolved")
    VERDICTS: ClassVar[tuple[str, ...]] = ("confirmed", "not confirmed")

    verdict: str
    n_speeds: int
    n_failed: int
    n_agree: int
    max_leading_delta_1_s: float | None
    n_not_resolved: int | Any = ABSENT

    @classmethod
    def from_points(cls, points: tuple[SpeedPoint, ...]) -> ValidateSummary:
        """The summary of a sweep: confirmed when there are computed points and every point agrees."""
        ok = [p for p in points if p.ok]
        n_agree = sum(1 for p in ok if p.verdict == AGREE)
        lead = [abs(p.leading_delta_re_1_s) for p in ok]
        return cls(verdict="confirmed" if (ok and n_agree == len(points)) else "not confirmed",
                   n_speeds=len(points), n_failed=len(points) - len(ok), n_agree=n_agree,
                   max_leading_delta_1_s=max(lead) if lead else None,
                   n_not_resolved=sum(1 for p in ok if p.verdict == NOT_RESOLVED))

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> ValidateSummary:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        verdict = _get(d, "verdict", path, string)
        if verdict not in cls.VERDICTS:
            raise fail(path + ("verdict",), f"expected one of {cls.VERDICTS}, got {verdict!r}")
        return cls(verdict=verdict, n_speeds=_get(d, "n_speeds", path, integer),
                   n_failed=_get(d, "n_failed", path, integer), n_agree=_get(d, "n_agree", path, integer),
                   max_leading_delta_1_s=_get(d, "max_leading_delta_1_s", path, _num_or_null),
                   n_not_resolved=_opt(d, "n_not_resolved", path, integer))

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in self.KEYS[:-1]}
        _put(out, "n_not_resolved", self.n_not_resolved)
        return out


@dataclass(frozen=True)
class MultiplierSet:
    """Floquet multipliers and exponents at one of the paper's speeds, with the stability word."""

    SCHEMA_DEF: ClassVar[str] = "multiplier_set"
    KEYS: ClassVar[tuple[str, ...]] = ("speed_rpm", "method", "multipliers", "exponents_1_s", "max_real_exponent",
                                       "max_multiplier_modulus", "stable", "stability")

    speed_rpm: float
    method: str
    multipliers: list
    exponents_1_s: list
    max_real_exponent: float | None
    max_multiplier_modulus: float | None
    stable: bool
    stability: str

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> MultiplierSet:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(speed_rpm=_get(d, "speed_rpm", path, number), method=_get(d, "method", path, string),
                   multipliers=_get(d, "multipliers", path, pairs),
                   exponents_1_s=_get(d, "exponents_1_s", path, pairs),
                   max_real_exponent=_get(d, "max_real_exponent", path, _num_or_null),
                   max_multiplier_modulus=_get(d, "max_multiplier_modulus", path, _num_or_null),
                   stable=_get(d, "stable", path, boolean), stability=_get(d, "stability", path, string))

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["multipliers"] = [list(z) for z in self.multipliers]
        out["exponents_1_s"] = [list(z) for z in self.exponents_1_s]
        return out


@dataclass(frozen=True)
class MapRecord:
    """The stability map (``linear_models.stability_map.StabilityMap.to_dict()`` plus band origins), kept as data.

    The report reads the grid axes and the band origins, typed here; the rest is drawn.
    """

    SCHEMA_DEF: ClassVar[str] = "map"

    data: dict
    damping_ratios: tuple[float, ...]
    asymmetry_factors: tuple[float, ...]
    band_origins: list | Any = ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> MapRecord:
        d = held(d, path)
        for k in ("method", "speeds_rpm", "max_real_exponent", "unstable_bands_rpm", "failures"):
            required(d, k, path)
        def origins(v, p):  # [damping][factor] -> the band origins of that cell (a list)
            v = held_list(v, p)
            for i, row in enumerate(v):
                for j, cell in enumerate(held_list(row, p + (i,))):
                    held_list(cell, p + (i, j))
            return v

        return cls(data=d, damping_ratios=tuple(_get(d, "damping_ratios", path, numbers)),
                   asymmetry_factors=tuple(_get(d, "asymmetry_factors", path, numbers)),
                   band_origins=_opt(d, "band_origins", path, origins))

    def to_dict(self) -> dict:
        return held(self.data, ())


@dataclass(frozen=True)
class CampbellRecord:
    """Campbell curves and critical speeds (``linear_models.campbell.CampbellDiagram.to_dict()``), kept as data."""

    SCHEMA_DEF: ClassVar[str] = "campbell"

    data: dict

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> CampbellRecord:
        d = held(d, path)
        for k in ("forward_hz", "backward_hz", "critical_speeds_rpm"):
            required(d, k, path)
        _get(d, "speeds_rpm", path, numbers)
        return cls(data=d)

    def to_dict(self) -> dict:
        return held(self.data, ())


@dataclass(frozen=True)
class TimeHistory:
    """The multibody tip response at the shown speed with the envelope of the identified leading exponent.

    ``signal`` has one value per ``t_s`` and ``envelope`` one per ``envelope_t_s`` (checked by
    :meth:`from_dict`).
    """

    SCHEMA_DEF: ClassVar[str] = "time_history"
    KEYS: ClassVar[tuple[str, ...]] = ("speed_rpm", "t_s", "signal", "signal_label", "envelope_t_s", "envelope",
                                       "identified_exponent_1_s")

    speed_rpm: float
    t_s: list
    signal: list
    signal_label: str
    envelope_t_s: list
    envelope: list
    identified_exponent_1_s: float

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> TimeHistory:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        h = cls(speed_rpm=_get(d, "speed_rpm", path, number), t_s=_get(d, "t_s", path, numbers),
                signal=_get(d, "signal", path, numbers), signal_label=_get(d, "signal_label", path, string),
                envelope_t_s=_get(d, "envelope_t_s", path, numbers), envelope=_get(d, "envelope", path, numbers),
                identified_exponent_1_s=_get(d, "identified_exponent_1_s", path, number))
        _same_length(d, ("t_s", "signal"), path)
        _same_length(d, ("envelope_t_s", "envelope"), path)
        return h

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, list) else v) for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class StepConvergence:
    """The identified leading exponent against the step, its Richardson limit and Floquet's value (1/s).

    ``step_s``, ``steps_per_period`` and ``leading_real_exponent_1_s`` have one entry per step
    count (checked by :meth:`from_dict`).
    """

    SCHEMA_DEF: ClassVar[str] = "step_convergence"
    KEYS: ClassVar[tuple[str, ...]] = ("speed_rpm", "step_s", "steps_per_period", "leading_real_exponent_1_s",
                                       "extrapolated_1_s", "reference_1_s")

    speed_rpm: float
    step_s: list
    steps_per_period: list
    leading_real_exponent_1_s: list
    extrapolated_1_s: float
    reference_1_s: float

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> StepConvergence:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        s = cls(speed_rpm=_get(d, "speed_rpm", path, number), step_s=_get(d, "step_s", path, numbers),
                steps_per_period=_get(d, "steps_per_period", path, _ints),
                leading_real_exponent_1_s=_get(d, "leading_real_exponent_1_s", path, numbers),
                extrapolated_1_s=_get(d, "extrapolated_1_s", path, number),
                reference_1_s=_get(d, "reference_1_s", path, number))
        _same_length(d, ("step_s", "steps_per_period", "leading_real_exponent_1_s"), path)
        return s

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, list) else v) for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class Mutation:
    """One deliberately broken linear model: flagged by the comparison or not, where, and its predicted band."""

    SCHEMA_DEF: ClassVar[str] = "mutation"
    KEYS: ClassVar[tuple[str, ...]] = ("name", "flagged", "n_speeds_flagged", "flagged_at_rpm", "band_rpm", "note")

    name: str
    flagged: bool
    n_speeds_flagged: int
    flagged_at_rpm: list
    band_rpm: list
    note: str

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> Mutation:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        return cls(name=_get(d, "name", path, string), flagged=_get(d, "flagged", path, boolean),
                   n_speeds_flagged=_get(d, "n_speeds_flagged", path, integer),
                   flagged_at_rpm=_get(d, "flagged_at_rpm", path, numbers), band_rpm=_get(d, "band_rpm", path, bands),
                   note=_get(d, "note", path, string))

    def to_dict(self) -> dict:
        return {"name": self.name, "flagged": self.flagged, "n_speeds_flagged": self.n_speeds_flagged,
                "flagged_at_rpm": list(self.flagged_at_rpm), "band_rpm": [list(b) for b in self.band_rpm],
                "note": self.note}


# ---------------------------------------------------------------------------- attached files
@dataclass(frozen=True)
class BeamSpeedCheck:
    """One speed of the beam-element check as the report reads it (the rest of the entry is kept as data)."""

    SCHEMA_DEF: ClassVar[str] = "beam_speed_check"

    speed_rpm: float
    role: str
    predicted_leading_1_s: float | None
    identified_leading_1_s: float | None
    leading_difference_1_s: float | None
    agree: bool
    data: dict

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> BeamSpeedCheck:
        d = held(d, path)
        return cls(speed_rpm=_get(d, "speed_rpm", path, number), role=_get(d, "role", path, string),
                   predicted_leading_1_s=_get(d, "predicted_leading_1_s", path, _num_or_null),
                   identified_leading_1_s=_get(d, "identified_leading_1_s", path, _num_or_null),
                   leading_difference_1_s=_get(d, "leading_difference_1_s", path, _num_or_null),
                   agree=_get(d, "agree", path, boolean), data=d)

    def to_dict(self) -> dict:
        return held(self.data, ())


@dataclass(frozen=True)
class BeamCheckRecord:
    """``beam_check.json`` (``rotorstab beam-check``: ``comparisons.harness.beam_check.BeamCheckResult``).

    The report reads the mesh, the dashpots, the first-mode damping, the band, the per-speed
    checks (their verdict ``agree`` is the harness's) and the convergence rows.
    """

    SCHEMA_DEF: ClassVar[str] = "beam_check"

    n_elements: int
    dashpot_n_s_m: float
    first_mode_damping_ratio: float | None
    speeds: tuple[BeamSpeedCheck, ...]
    band_rpm: tuple[float, float] | None
    convergence_rows: tuple[tuple[int, float | None, float | None], ...]
    data: dict

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> BeamCheckRecord:
        d = held(d, path)
        band = _get(d, "band", path, _nullable(mapping))
        band_rpm = None
        if band is not None:
            p = path + ("band",)
            band_rpm = (_get(band, "lower_rpm", p, number), _get(band, "upper_rpm", p, number))
        conv = _get(d, "convergence", path, mapping)
        rows = []
        for i, r in enumerate(_get(conv, "rows", path + ("convergence",), held_list)):
            p = path + ("convergence", "rows", i)
            r = mapping(r, p)
            rows.append((_get(r, "n_elements", p, integer), _get(r, "f1_hz", p, _num_or_null),
                         _get(r, "f2_hz", p, _num_or_null)))
        return cls(n_elements=_get(d, "n_elements", path, integer),
                   dashpot_n_s_m=_get(d, "dashpot_n_s_m", path, number),
                   first_mode_damping_ratio=_get(d, "first_mode_damping_ratio", path, _num_or_null),
                   speeds=tuple(BeamSpeedCheck.from_dict(s, path + ("speeds", i))
                                for i, s in enumerate(_get(d, "speeds", path, held_list))),
                   band_rpm=band_rpm, convergence_rows=tuple(rows), data=d)

    def to_dict(self) -> dict:
        return held(self.data, ())




@dataclass(frozen=True)
class ForcedRecord:
    """``forced.json`` (``rotorstab forced [--mbs]``: ``comparisons.harness.rig_tests.run_forced``).

    Arrays are ``[sensor][direction][speed]`` with null where there is no steady state. With the
    multibody runs (``mbs_amplitude_m`` present) the harness's comparison is there too:
    ``amplitude_rel_error``, ``phase_error_deg``, ``mbs_verdict`` (one of
    :data:`FORCED_VERDICTS`) and the ``tolerances`` they were judged with; the report shows them.
    """

    SCHEMA_DEF: ClassVar[str] = "forced"
    MBS_KEYS: ClassVar[tuple[str, ...]] = ("mbs_phase_deg", "amplitude_rel_error", "phase_error_deg",
                                           "mbs_verdict", "tolerances")

    sensor_names: tuple[str, ...]
    directions: tuple[str, ...]
    speeds_rpm: tuple[float, ...]
    unbalance_kg_m: float | None | Any
    amplitude_m: list
    phase_deg: list
    mbs_amplitude_m: list | Any
    mbs_phase_deg: list | Any
    amplitude_rel_error: list | Any
    phase_error_deg: list | Any
    mbs_verdict: list | Any
    amplitude_rtol: float | Any
    phase_tol_deg: float | Any
    data: dict

    @property
    def has_mbs(self) -> bool:
        """True when the multibody runs (and so the harness's verdicts) are in the payload."""
        return self.mbs_amplitude_m is not ABSENT

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> ForcedRecord:
        d = held(d, path)
        names = tuple(_get(mapping(s, path + ("sensors", i)), "name", path + ("sensors", i), string)
                      for i, s in enumerate(_get(d, "sensors", path, held_list)))
        dirs = tuple(_get(d, "directions", path, strings))
        speeds = tuple(_get(d, "speeds_rpm", path, numbers))
        unstable = _get(d, "unstable", path, held_list)
        for i, x in enumerate(unstable):
            boolean(x, path + ("unstable", i))
        shape = (len(names), len(dirs), len(speeds))

        def grid(v, p, read=_num_or_null):
            v = held_list(v, p)
            if len(v) != shape[0]:
                raise fail(p, f"expected {shape[0]} sensors, got {len(v)}")
            for i, per_dir in enumerate(v):
                per_dir = held_list(per_dir, p + (i,))
                if len(per_dir) != shape[1]:
                    raise fail(p + (i,), f"expected {shape[1]} directions, got {len(per_dir)}")
                for j, row in enumerate(per_dir):
                    row = held_list(row, p + (i, j))
                    if len(row) != shape[2]:
                        raise fail(p + (i, j), f"expected {shape[2]} speeds, got {len(row)}")
                    for k, x in enumerate(row):
                        read(x, p + (i, j, k))
            return v

        def verdict(x, p):
            if x not in FORCED_VERDICTS:
                raise fail(p, f"expected one of {FORCED_VERDICTS}, got {x!r:.40}")
            return x

        mbs = _opt(d, "mbs_amplitude_m", path, grid)
        rtol = phase = ABSENT
        extra: dict[str, Any] = {k: ABSENT for k in cls.MBS_KEYS}
        if mbs is not ABSENT:
            for k in cls.MBS_KEYS:
                required(d, k, path)
            extra["mbs_phase_deg"] = _get(d, "mbs_phase_deg", path, grid)
            extra["amplitude_rel_error"] = _get(d, "amplitude_rel_error", path, grid)
            extra["phase_error_deg"] = _get(d, "phase_error_deg", path, grid)
            extra["mbs_verdict"] = _get(d, "mbs_verdict", path, lambda v, p: grid(v, p, verdict))
            tol = _get(d, "tolerances", path, mapping)
            rtol = _get(tol, "amplitude_rtol", path + ("tolerances",), number)
            phase = _get(tol, "phase_deg", path + ("tolerances",), number)
        return cls(sensor_names=names, directions=dirs, speeds_rpm=speeds,
                   unbalance_kg_m=_opt(d, "unbalance_kg_m", path, _num_or_null),
                   amplitude_m=_get(d, "amplitude_m", path, grid), phase_deg=_get(d, "phase_deg", path, grid),
                   mbs_amplitude_m=mbs, mbs_phase_deg=extra["mbs_phase_deg"],
                   amplitude_rel_error=extra["amplitude_rel_error"], phase_error_deg=extra["phase_error_deg"],
                   mbs_verdict=extra["mbs_verdict"], amplitude_rtol=rtol, phase_tol_deg=phase, data=d)

    def to_dict(self) -> dict:
        return held(self.data, ())


# ---------------------------------------------------------------------------- the payload
@dataclass(frozen=True)
class ValidateResults:
    """What ``results.json`` holds: the job's inputs, the per-speed points, the verdict and the extras.

    The extras (map to findings) are :data:`ABSENT` after ``rotorstab validate --sweep-only``;
    ``beam_check`` and ``forced_response`` are there when ``DIR/beam_check.json`` /
    ``DIR/forced.json`` were attached. ``config`` (the description) and ``software`` are kept
    as data; the report lists them.
    """

    SCHEMA_DEF: ClassVar[str] = "validate"
    KEYS: ClassVar[tuple[str, ...]] = (
        "schema", "kind", "created_utc", "software", "config", "settings", "tolerances", "summary", "speeds",
        "unstable_bands_rpm", "map", "campbell", "warnings", "multipliers", "time_history", "step_convergence",
        "mutations", "band_origins", "findings", "findings_evidence", "timings_s", "wall_time_s", "beam_check",
        "forced_response")
    #: The fields only a full validation run writes (``rotorstab validate --sweep-only`` writes none).
    EXTRAS: ClassVar[tuple[str, ...]] = ("map", "campbell", "multipliers", "time_history", "step_convergence",
                                         "findings", "mutations")

    created_utc: str
    software: dict
    config: dict
    settings: ValidateSettings
    tolerances: ValidateTolerances
    summary: ValidateSummary
    speeds: tuple[SpeedPoint, ...]
    unstable_bands_rpm: list
    map: MapRecord | Any = ABSENT
    campbell: CampbellRecord | Any = ABSENT
    warnings: tuple[str, ...] | Any = ABSENT
    multipliers: dict[str, MultiplierSet] | Any = ABSENT
    time_history: TimeHistory | Any = ABSENT
    step_convergence: StepConvergence | Any = ABSENT
    mutations: tuple[Mutation, ...] | Any = ABSENT
    band_origins: list | Any = ABSENT
    findings: tuple[str, ...] | Any = ABSENT
    findings_evidence: list | Any = ABSENT
    timings_s: dict | Any = ABSENT
    wall_time_s: float | Any = ABSENT
    beam_check: BeamCheckRecord | Any = ABSENT
    forced_response: ForcedRecord | Any = ABSENT

    @property
    def modal_damping_ratio(self) -> float | None:
        """The described modal damping ratio (``config.damping.modal_damping_ratio``; None if not given)."""
        damping = self.config.get("damping")
        return damping.get("modal_damping_ratio") if isinstance(damping, Mapping) else None

    @property
    def sweep_only(self) -> bool:
        """True when none of the :data:`EXTRAS` was computed (``rotorstab validate --sweep-only``)."""
        return all(getattr(self, k) is ABSENT for k in self.EXTRAS)

    def with_warning(self, text: str) -> ValidateResults:
        """A copy with ``text`` appended to ``warnings``."""
        return dataclasses.replace(self, warnings=(*(self.warnings or ()), text))

    @classmethod
    def from_dict(cls, d: Any, path: KeyPath = ()) -> ValidateResults:
        d = mapping(d, path)
        _known(d, cls.KEYS, path)
        if _get(d, "schema", path, string) != SCHEMA:
            raise fail(path + ("schema",), f"expected {SCHEMA!r}, got {d['schema']!r}")
        if _get(d, "kind", path, string) != VALIDATE_KIND:
            raise fail(path + ("kind",), f"expected {VALIDATE_KIND!r}, got {d['kind']!r}")

        def config(v, p):
            v = held(v, p)
            damping = optional(v, "damping")
            if damping is not ABSENT:
                _opt(mapping(damping, p + ("damping",)), "modal_damping_ratio", p + ("damping",), number)
            return v

        def multipliers(v, p):
            return {str(k): MultiplierSet.from_dict(s, p + (k,)) for k, s in mapping(v, p).items()}

        def timings(v, p):
            v = held(v, p)
            for k, x in v.items():
                number(x, p + (k,))
            return v

        return cls(
            created_utc=_get(d, "created_utc", path, string), software=_get(d, "software", path, held),
            config=_get(d, "config", path, config), settings=_get(d, "settings", path, ValidateSettings.from_dict),
            tolerances=_get(d, "tolerances", path, ValidateTolerances.from_dict),
            summary=_get(d, "summary", path, ValidateSummary.from_dict),
            speeds=_get(d, "speeds", path, lambda v, p: tuple(SpeedPoint.from_dict(e, p + (i,))
                                                             for i, e in enumerate(held_list(v, p)))),
            unstable_bands_rpm=_get(d, "unstable_bands_rpm", path, bands),
            map=_opt(d, "map", path, MapRecord.from_dict), campbell=_opt(d, "campbell", path, CampbellRecord.from_dict),
            warnings=_opt(d, "warnings", path, lambda v, p: tuple(strings(v, p))),
            multipliers=_opt(d, "multipliers", path, multipliers),
            time_history=_opt(d, "time_history", path, TimeHistory.from_dict),
            step_convergence=_opt(d, "step_convergence", path, StepConvergence.from_dict),
            mutations=_opt(d, "mutations", path, lambda v, p: tuple(Mutation.from_dict(m, p + (i,))
                                                                   for i, m in enumerate(held_list(v, p)))),
            band_origins=_opt(d, "band_origins", path, held_list),
            findings=_opt(d, "findings", path, lambda v, p: tuple(strings(v, p))),
            findings_evidence=_opt(d, "findings_evidence", path, held_list),
            timings_s=_opt(d, "timings_s", path, timings), wall_time_s=_opt(d, "wall_time_s", path, number),
            beam_check=_opt(d, "beam_check", path, BeamCheckRecord.from_dict),
            forced_response=_opt(d, "forced_response", path, ForcedRecord.from_dict))

    def to_dict(self) -> dict:
        """The ``results.json`` object, keys in the order the job has always written them."""
        out: dict[str, Any] = {"schema": SCHEMA, "kind": VALIDATE_KIND, "created_utc": self.created_utc,
                               "software": held(self.software, ()), "config": held(self.config, ()),
                               "settings": self.settings.to_dict(), "tolerances": self.tolerances.to_dict(),
                               "summary": self.summary.to_dict(), "speeds": [p.to_dict() for p in self.speeds],
                               "unstable_bands_rpm": [list(b) for b in self.unstable_bands_rpm]}

        def dump(v):
            return v if v is ABSENT else v.to_dict()

        _put(out, "map", dump(self.map))
        _put(out, "campbell", dump(self.campbell))
        _put(out, "warnings", list(self.warnings) if self.warnings is not ABSENT else ABSENT)
        _put(out, "multipliers", {k: s.to_dict() for k, s in self.multipliers.items()}
             if self.multipliers is not ABSENT else ABSENT)
        _put(out, "time_history", dump(self.time_history))
        _put(out, "step_convergence", dump(self.step_convergence))
        _put(out, "mutations", [m.to_dict() for m in self.mutations] if self.mutations is not ABSENT else ABSENT)
        _put(out, "band_origins", held_list(self.band_origins, ()) if self.band_origins is not ABSENT else ABSENT)
        _put(out, "findings", list(self.findings) if self.findings is not ABSENT else ABSENT)
        _put(out, "findings_evidence", held_list(self.findings_evidence, ())
             if self.findings_evidence is not ABSENT else ABSENT)
        _put(out, "timings_s", dict(self.timings_s) if self.timings_s is not ABSENT else ABSENT)
        _put(out, "wall_time_s", self.wall_time_s)
        _put(out, "beam_check", dump(self.beam_check))
        _put(out, "forced_response", dump(self.forced_response))
        return out


#: Every payload type of this module, for the test that checks them against the schema document.
PAYLOAD_TYPES = (HillBlock, FloquetBlock, IdentifiedBlock, MatchedPair, PointSettings, SpeedPoint, ValidateSettings,
                 ValidateTolerances, ValidateSummary, MultiplierSet, MapRecord, CampbellRecord, TimeHistory,
                 StepConvergence, Mutation, BeamSpeedCheck, BeamCheckRecord, ForcedRecord, ValidateResults)
