"""Stability measured on the rig: identify Floquet exponents from a spin test and judge the models.

A spin test (``docs/spintest.md``): the rotor at constant speed, the rotor end hit by a
hammer several times, accelerometers, the hammer force and the rotor angle recorded in
UFF dataset 58 (the record contract below). :func:`identify_records` turns such records
into the leading Floquet exponent with a standard deviation from the data
(:mod:`comparisons.testlab.periodic_id`), a verdict, and the agreement of every model with
it: the configured description (Floquet at the identified speed) and each of ``validate``'s
mutations (:mod:`comparisons.harness.mutations`). :func:`run_spintest` makes the records on
the multibody model (:func:`mbs_models.spin_hits.simulate_spin_hits`) and writes them in
the same contract, so a simulated and a measured test are read by the same code.

Record contract (UFF dataset 58, function type 1 = time response)
------------------------------------------------------------------
* acceleration, m/s^2 (ordinate type 12): ``response_node`` = 1-based index into the
  description's ``[rig]`` sensors, ``response_dir`` 2 = y, 3 = z;
* hammer force, N (ordinate type 13), optional (it marks the end of the blow);
* rotor angle psi(t), rad (ordinate type 0, name ``tacho psi``, as ``runup`` writes it);
* the records of one hit share ``load_case_id`` (1, 2, ...) and one time axis, which may
  start before the blow (pre-trigger).

A file of **one** load case without a hammer force, or whose force is on for more than
half of the record (:data:`AMBIENT_FORCE_FRACTION`), is an ambient test: its exponents are
identified output-only (covariance-driven, :func:`comparisons.testlab.periodic_id.identify_ambient`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from physical_description import Description

from comparisons.testlab.frf import add_measurement_noise
from comparisons.testlab.periodic_id import (
    PeriodicIdError,
    PeriodicIdentification,
    ambient_min_periods,
    identify_ambient,
    identify_free_decays,
    lift,
)
from comparisons.testlab.uff import DIRECTION_CODES, read_uff58

__all__ = [
    "SpinTestError", "SpinIdentification", "HitRecords", "records_to_hits", "identify_hits", "identify_records",
    "identify_file", "spintest_records", "run_spintest", "SPEED_TOL", "MODEL_TOL_1_S", "VERDICT_SIGMAS",
    "STABLE", "UNSTABLE", "UNDECIDED", "SPIN_VERDICTS", "CONFIGURED", "predicted_leading", "verdict_of", "judge",
    "spin_point", "run_spin_sweep", "plan_rows", "point_file_name", "is_ambient", "ambient_records",
    "AMBIENT_TARGET_1_S",
]

#: Ordinate types of the record contract (UFF specific data types).
ORD_ACCELERATION, ORD_FORCE, ORD_ANGLE = 12, 13, 0
#: Name of the rotor-angle record (as ``runup`` writes it).
TACHO_NAME = "tacho psi"
#: Relative speed tolerance: ``--speed-rpm`` against the rotor angle, and the drift within a
#: record or between hits. 0.5 % of 1300 rpm is 6.5 rpm, half the unstable band's width
#: (15 rpm): a larger error would put the prediction at another point of the band.
SPEED_TOL = 5e-3
#: Model tolerance added to 3 std in each agreement, 1/s: the linear model's own accuracy
#: against the multibody model is 4.5e-5 1/s (validate), the integrator and the ADC filter
#: of a simulated test add ~1e-4; 0.003 1/s is the accuracy the spin test is asked to show.
MODEL_TOL_1_S = 0.003
#: Standard deviations of the decision: undecided when 0 lies within 3 std, agree within
#: 3 std (+ the model tolerance) -- a 0.3 % false alarm rate for a Gaussian error.
VERDICT_SIGMAS = 3.0
#: The free decay starts this long after the end of the blow, s: a rig ADC's anti-aliasing
#: FIR spreads the pulse over its half length (10 samples = 5 ms at 2048 Hz here).
POST_PULSE_S = 0.01
#: The blow ends where the force falls below this fraction of its peak.
FORCE_END_FRACTION = 0.01
#: Share of the record in which the force exceeds FORCE_END_FRACTION of its peak above which
#: the excitation is ambient (a hammer blow is on for 1 ms of seconds).
AMBIENT_FORCE_FRACTION = 0.5
#: Start-up transient dropped from a simulated ambient run, s: the tube starts at rest and
#: its least damped modes (Re rho ~ -2.2 1/s outside the band) settle to 1 % in 2 s.
AMBIENT_SETTLE_S = 2.0
#: Half-width (3 std) of the leading exponent the ambient planner sizes the record for, 1/s.
AMBIENT_TARGET_1_S = 0.05
#: Fewest hits of a test: the jackknife std needs two.
MIN_HITS = 2
#: Fewest periods of free decay per hit that the identification accepts.
MIN_PERIODS = 8
#: Largest file ``identify`` reads, bytes (refused before parsing): 6 hits x 3 s x 5
#: channels at 2048 Hz are 3 MB in binary double; 2 GB would exhaust a laptop's memory.
MAX_FILE_BYTES = 2 * 1024**3

STABLE, UNSTABLE, UNDECIDED = "stable", "unstable", "undecided"
SPIN_VERDICTS = (STABLE, UNSTABLE, UNDECIDED)
#: Model name of the configured description in ``models``.
CONFIGURED = "configured"


class SpinTestError(ValueError):
    """Spin-test records that cannot be identified; one line naming the file and the record."""


@dataclass(frozen=True)
class HitRecords:
    """The records of one hit: time axis, rotor angle, accelerations, force (or None)."""

    hit: int
    times_s: np.ndarray
    psi_rad: np.ndarray
    channels: tuple          # ((sensor index 0-based, direction code), ...)
    acceleration_m_s2: np.ndarray  # (channels, n)
    force_n: np.ndarray | None


@dataclass(frozen=True)
class SpinIdentification:
    """An identified spin test and its models; ``to_dict`` is the ``identify`` JSON."""

    speed_rpm: float
    hits: int
    identification: PeriodicIdentification
    verdict: str
    models: tuple  # ({"name", "predicted_leading_1_s", "agree"}, ...)

    @property
    def configured_agrees(self) -> bool:
        return bool(next(m["agree"] for m in self.models if m["name"] == CONFIGURED))

    def to_dict(self) -> dict:
        ident = self.identification
        return {
            "speed_rpm": self.speed_rpm, "hits": self.hits, "method": ident.method,
            "exponents_1_s": [[float(z.real), float(z.imag)] for z in ident.exponents],
            "leading": {"real_1_s": float(ident.leading.real), "imag_1_s": float(ident.leading.imag),
                        "std_1_s": float(ident.leading_std_1_s)},
            "verdict": self.verdict, "models": [dict(m) for m in self.models],
        }


# --------------------------------------------------------------------------- reading
def _rec_name(r: dict, i: int) -> str:
    return f"record {i + 1} ({r.get('name', '')!r}, load case {r.get('load_case_id', 0)})"


def records_to_hits(records: Sequence[dict], desc: Description, source: str) -> list[HitRecords]:
    """Group UFF time records by ``load_case_id`` into hits (the contract of the module docstring).

    Raises
    ------
    SpinTestError
        No acceleration record, records of one hit on different time axes, NaN samples, a
        sensor index outside ``[rig]``, a direction other than 2 / 3, an unknown ordinate type.
    """
    n_sensors = len(desc.rig.sensors)
    groups: dict[int, dict] = {}
    for i, r in enumerate(records):
        if r.get("kind") != "time":
            continue
        name = _rec_name(r, i)
        x, data = np.asarray(r["x"], dtype=float), np.asarray(r["data"], dtype=float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(data))):
            raise SpinTestError(f"{source}: {name}: NaN or infinite samples")
        g = groups.setdefault(int(r.get("load_case_id", 0)), {"x": x, "x_name": name, "acc": [], "force": None,
                                                              "psi": None})
        if g["x"].shape != x.shape or not np.allclose(g["x"], x, rtol=0, atol=1e-9 * max(1.0, abs(x[-1]))):
            raise SpinTestError(f"{source}: {name}: its time axis differs from {g['x_name']} of the same hit "
                                "(the records of one hit must share one time axis)")
        ot = int(r.get("ordinate_type", -1))
        if ot == ORD_ACCELERATION:
            node, d = int(r["response_node"]), int(r["response_dir"])
            if not 1 <= node <= n_sensors:
                raise SpinTestError(f"{source}: {name}: response_node = {node} is not a [rig] sensor "
                                    f"(1..{n_sensors}: {', '.join(s['name'] for s in desc.rig.sensors)})")
            if d not in DIRECTION_CODES.values():
                raise SpinTestError(f"{source}: {name}: response_dir = {d}: expected 2 (y) or 3 (z)")
            g["acc"].append(((node - 1, d), data))
        elif ot == ORD_FORCE:
            g["force"] = data
        elif ot == ORD_ANGLE and str(r.get("name", "")).strip() == TACHO_NAME:
            g["psi"] = data
        else:
            raise SpinTestError(f"{source}: {name}: ordinate type {ot} is none of the contract's (12 acceleration, "
                                f"13 force, 0 with name {TACHO_NAME!r})")
    if not any(g["acc"] for g in groups.values()):
        raise SpinTestError(f"{source}: no acceleration record (dataset 58, function type 1, ordinate type 12)")
    hits = []
    first_channels = None
    for lc in sorted(groups):
        g = groups[lc]
        if not g["acc"]:
            raise SpinTestError(f"{source}: load case {lc} ({g['x_name']}): no acceleration record in this hit")
        g["acc"].sort(key=lambda c: c[0])
        channels = tuple(c for c, _ in g["acc"])
        if first_channels is None:
            first_channels = channels
        elif channels != first_channels:
            raise SpinTestError(f"{source}: load case {lc}: channels {channels} differ from the first hit's "
                                f"{first_channels} (every hit must record the same sensors)")
        hits.append(HitRecords(hit=lc, times_s=g["x"], psi_rad=g["psi"], channels=channels,
                               acceleration_m_s2=np.array([a for _, a in g["acc"]]), force_n=g["force"]))
    return hits


def _speed_of(h: HitRecords, source: str) -> float:
    """Mean speed of one hit from its rotor angle, rpm; refuses a drift > SPEED_TOL within the record."""
    t, psi = h.times_s, np.unwrap(h.psi_rad)
    half = t.size // 2
    if half < 2:
        raise SpinTestError(f"{source}: load case {h.hit}: too few samples ({t.size}) for a speed")
    w1 = np.polyfit(t[:half], psi[:half], 1)[0]
    w2 = np.polyfit(t[half:], psi[half:], 1)[0]
    w = np.polyfit(t, psi, 1)[0]
    if not w > 0:
        raise SpinTestError(f"{source}: load case {h.hit}, {TACHO_NAME!r}: the rotor angle does not increase "
                            f"(mean speed {w * 30 / math.pi:.4g} rpm)")
    if abs(w2 - w1) > SPEED_TOL * w:
        raise SpinTestError(f"{source}: load case {h.hit}, {TACHO_NAME!r}: the speed drifts from "
                            f"{w1 * 30 / math.pi:.2f} to {w2 * 30 / math.pi:.2f} rpm within the record (more than "
                            f"{SPEED_TOL:.1%}); a spin test needs a constant speed")
    return float(w * 30.0 / math.pi)


def _speed(hits: list[HitRecords], speed_rpm: float | None, source: str) -> float:
    measured = [(h.hit, _speed_of(h, source)) for h in hits if h.psi_rad is not None]
    if len(measured) not in (0, len(hits)):
        missing = next(h.hit for h in hits if h.psi_rad is None)
        raise SpinTestError(f"{source}: load case {missing}: no {TACHO_NAME!r} record while other hits have one")
    if not measured:
        if speed_rpm is None:
            raise SpinTestError(f"{source}: no rotor angle record ({TACHO_NAME!r}, ordinate type 0) and no "
                                "--speed-rpm: the speed and the phase are unknown")
        return float(speed_rpm)
    speeds = np.array([s for _, s in measured])
    mean = float(speeds.mean())
    for lc, s in measured:
        if abs(s - mean) > SPEED_TOL * mean:
            raise SpinTestError(f"{source}: load case {lc}: speed {s:.2f} rpm differs from the hits' mean "
                                f"{mean:.2f} rpm by more than {SPEED_TOL:.1%} (the speed varies between hits)")
    if speed_rpm is not None:
        if abs(float(speed_rpm) - mean) > SPEED_TOL * mean:
            raise SpinTestError(f"--speed-rpm = {speed_rpm:g}: differs from the speed of the rotor angle in {source} "
                                f"({mean:.2f} rpm) by more than {SPEED_TOL:.1%}")
        return float(speed_rpm)
    return mean


def _free_decay_start(h: HitRecords) -> float:
    """Time after which the record is a free decay: POST_PULSE_S after the blow's end."""
    if h.force_n is not None and np.max(np.abs(h.force_n)) > 0:
        f = np.abs(h.force_n)
        end = h.times_s[np.flatnonzero(f >= FORCE_END_FRACTION * f.max())[-1]]
    else:  # no force record: the blow is at the largest response
        end = h.times_s[int(np.argmax(np.sum(np.abs(h.acceleration_m_s2), axis=0)))]
    return float(end + POST_PULSE_S)


def is_ambient(hits: list[HitRecords]) -> bool:
    """One load case without a hammer force, or with a force on for most of the record."""
    if len(hits) != 1:
        return False
    f = hits[0].force_n
    if f is None or not np.max(np.abs(f)) > 0:
        return True
    f = np.abs(f)
    return float(np.mean(f >= FORCE_END_FRACTION * f.max())) > AMBIENT_FORCE_FRACTION


def identify_hits(hits: list[HitRecords], speed_rpm: float | None, source: str) -> tuple[float, PeriodicIdentification]:
    """(speed rpm, identification) of the grouped hits (or of one ambient record)."""
    speed = _speed(hits, speed_rpm, source)
    omega = speed * math.pi / 30.0
    if is_ambient(hits):
        h = hits[0]
        psi = np.unwrap(h.psi_rad) if h.psi_rad is not None else omega * h.times_s
        name = f"{source}: load case {h.hit} (ambient)"
        try:
            rec = lift(h.times_s, psi, h.acceleration_m_s2, start_s=float(h.times_s[0]), name=name)
        except PeriodicIdError as exc:
            raise SpinTestError(str(exc)) from exc
        try:
            return speed, identify_ambient(rec)
        except PeriodicIdError as exc:
            raise SpinTestError(f"{name}: {exc}") from exc
    lifted, angles = [], []
    for h in hits:
        psi = np.unwrap(h.psi_rad) if h.psi_rad is not None else omega * h.times_s
        angles.append((psi, _free_decay_start(h)))
        name = f"{source}: load case {h.hit}"
        try:
            rec = lift(h.times_s, psi, h.acceleration_m_s2, start_s=angles[-1][1], name=name)
        except PeriodicIdError as exc:
            raise SpinTestError(str(exc)) from exc
        if rec.data.shape[0] < MIN_PERIODS:
            raise SpinTestError(f"{name}: {rec.data.shape[0]} periods of free decay after the blow, need >= "
                                f"{MIN_PERIODS} (T_P = {rec.period_s:.4g} s: record longer than "
                                f"{MIN_PERIODS * rec.period_s + POST_PULSE_S:.3g} s after the blow)")
        lifted.append(rec)
    m = min(r.phases for r in lifted)
    if any(r.phases != m for r in lifted):  # same phases in every hit (uneven sample rates)
        lifted = [lift(h.times_s, psi, h.acceleration_m_s2, start_s=start, phases=m)
                  for h, (psi, start) in zip(hits, angles)]
    try:
        return speed, identify_free_decays(lifted)
    except PeriodicIdError as exc:
        raise SpinTestError(f"{source}: {exc}") from exc


# --------------------------------------------------------------------------- judging
def predicted_leading(desc: Description, speed_rpm: float) -> dict[str, float]:
    """Largest real Floquet exponent of the configured model and of each mutation at ``speed_rpm``, 1/s."""
    from linear_models.floquet import floquet
    from linear_models.rotor import glider_system

    from comparisons.harness.mutations import MUTATIONS

    out = {CONFIGURED: float(np.max(np.asarray(floquet(glider_system(desc, speed_rpm)).exponents).real))}
    for name, build in MUTATIONS.items():
        out[name] = float(np.max(np.asarray(floquet(build(desc, speed_rpm)).exponents).real))
    return out


def verdict_of(leading_1_s: float, std_1_s: float) -> str:
    """``stable`` / ``unstable``, or ``undecided`` when 0 lies within VERDICT_SIGMAS std."""
    if abs(leading_1_s) <= VERDICT_SIGMAS * std_1_s:
        return UNDECIDED
    return UNSTABLE if leading_1_s > 0 else STABLE


def judge(desc: Description, speed_rpm: float, ident: PeriodicIdentification,
          hits: int | None = None) -> SpinIdentification:
    """The verdict and every model's agreement with the identified leading exponent.

    ``hits`` : the test's hits (default the identification's records: for an ambient record
    those are its jackknife segments, so the caller passes 1).
    """
    lead, std = float(ident.leading.real), float(ident.leading_std_1_s)
    bound = VERDICT_SIGMAS * std + MODEL_TOL_1_S
    models = tuple({"name": n, "predicted_leading_1_s": p, "agree": bool(abs(lead - p) <= bound)}
                   for n, p in predicted_leading(desc, speed_rpm).items())
    return SpinIdentification(speed_rpm=float(speed_rpm), hits=int(ident.records if hits is None else hits),
                              identification=ident,
                              verdict=verdict_of(lead, std), models=models)


def identify_records(desc: Description, records: Sequence[dict], source: str,
                     speed_rpm: float | None = None) -> SpinIdentification:
    """Identify and judge UFF records in the contract (see the module docstring)."""
    hits = records_to_hits(records, desc, source)
    speed, ident = identify_hits(hits, speed_rpm, source)
    return judge(desc, speed, ident, hits=len(hits))


def identify_file(desc: Description, path: str | Path, speed_rpm: float | None = None) -> SpinIdentification:
    """:func:`identify_records` on a UFF file; refuses a file larger than MAX_FILE_BYTES before reading."""
    p = Path(path)
    if p.is_file() and p.stat().st_size > MAX_FILE_BYTES:
        raise SpinTestError(f"{p}: {p.stat().st_size / 1e9:.2f} GB, more than the limit "
                            f"{MAX_FILE_BYTES / 1e9:.2f} GB")
    return identify_records(desc, read_uff58(p), str(p), speed_rpm)


# --------------------------------------------------------------------------- simulated test
def spintest_records(desc: Description, hits, noise_ratio: float, rng: np.random.Generator) -> list[dict]:
    """UFF records of simulated hits in the contract, with measurement noise on every channel."""
    out = []
    for j, h in enumerate(hits, start=1):
        t = h.times_s
        out.append({"kind": "time", "name": TACHO_NAME, "response_node": 0, "response_dir": 1, "x": t,
                    "data": h.psi_rad, "unit": "rad", "load_case_id": j})
        force = add_measurement_noise(h.force_n[None], noise_ratio, rng)[0]
        plane = "horizontal" if h.plane == 0 else "vertical"
        out.append({"kind": "time", "name": f"force rotor end:{plane}", "response_node": len(desc.rig.sensors) + 1,
                    "response_dir": DIRECTION_CODES[plane], "x": t, "data": force, "unit": "N", "load_case_id": j})
        acc = add_measurement_noise(h.acceleration_m_s2, noise_ratio, rng)
        for s, sen in enumerate(desc.rig.sensors):
            for d, dname in enumerate(("horizontal", "vertical")):
                out.append({"kind": "time", "name": f"acc {sen['name']}:{dname}", "response_node": s + 1,
                            "response_dir": DIRECTION_CODES[dname], "x": t, "data": acc[s, d],
                            "unit": "m/s^2", "load_case_id": j})
    return out


def ambient_records(desc: Description, rec, noise_ratio: float, rng: np.random.Generator) -> list[dict]:
    """UFF records of a simulated ambient run (one load case, forces in y and z) with noise."""
    t = rec.times_s
    out = [{"kind": "time", "name": TACHO_NAME, "response_node": 0, "response_dir": 1, "x": t, "data": rec.psi_rad,
            "unit": "rad", "load_case_id": 1}]
    force = add_measurement_noise(rec.force_n, noise_ratio, rng)
    for d, dname in enumerate(("horizontal", "vertical")):
        out.append({"kind": "time", "name": f"ambient force rotor end:{dname}", "response_node": len(desc.rig.sensors) + 1,
                    "response_dir": DIRECTION_CODES[dname], "x": t, "data": force[d], "unit": "N", "load_case_id": 1})
    acc = add_measurement_noise(rec.acceleration_m_s2, noise_ratio, rng)
    for s, sen in enumerate(desc.rig.sensors):
        for d, dname in enumerate(("horizontal", "vertical")):
            out.append({"kind": "time", "name": f"acc {sen['name']}:{dname}", "response_node": s + 1,
                        "response_dir": DIRECTION_CODES[dname], "x": t, "data": acc[s, d], "unit": "m/s^2",
                        "load_case_id": 1})
    return out


def run_spintest(desc: Description, speed_rpm: float, *, hits: int = 6, record_s: float = 3.0,
                 noise_ratio: float | None = None, seed: int = 0, excitation: str = "hammer",
                 progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Simulate a spin test on the multibody model; returns its UFF records (the contract).

    ``hammer``: hits at random rotor angles (seeded), alternately y and z, at the rotor end.
    ``ambient``: one run of ``record_s`` (after :data:`AMBIENT_SETTLE_S` dropped) under the
    band-limited random force of :func:`mbs_models.spin_hits.simulate_ambient`. Noise
    ``noise_ratio`` (default ``desc.rig.noise_ratio``) of each channel's RMS.
    """
    from mbs_models.spin_hits import simulate_ambient, simulate_spin_hits

    rng = np.random.default_rng(seed)
    nr = desc.rig.noise_ratio if noise_ratio is None else float(noise_ratio)
    if excitation == "ambient":
        rec = simulate_ambient(desc, speed_rpm, record_s=float(record_s) + AMBIENT_SETTLE_S, rng=rng)
        keep = rec.times_s >= AMBIENT_SETTLE_S
        rec = type(rec)(times_s=rec.times_s[keep], acceleration_m_s2=rec.acceleration_m_s2[..., keep],
                        force_n=rec.force_n[:, keep], psi_rad=rec.psi_rad[keep], n_steps=rec.n_steps,
                        wall_time_s=rec.wall_time_s)
        if progress is not None:
            progress(1, 1)
        return ambient_records(desc, rec, nr, rng)
    if excitation != "hammer":
        raise SpinTestError(f"excitation = {excitation!r}: expected 'hammer' or 'ambient'")
    angles = rng.uniform(0.0, 2.0 * math.pi, int(hits))
    planes = [j % 2 for j in range(int(hits))]
    sim = simulate_spin_hits(desc, speed_rpm, angles, planes, record_s=record_s, progress=progress)
    return spintest_records(desc, sim, nr, rng)



# --------------------------------------------------------------------------- sweep and planning
def spin_point(desc: Description, speed_rpm: float, uff_path: str, *, hits: int, record_s: float,
               noise_ratio: float | None, seed: int, excitation: str = "hammer") -> dict:
    """One speed of a spin-test sweep: simulate, write ``uff_path`` (the contract), identify it from the file.

    Returns the ``identify`` payload with ``"uff"`` (the file). Top-level so an executor's
    worker can run it.
    """
    from comparisons.testlab.uff import write_uff58

    write_uff58(uff_path, run_spintest(desc, speed_rpm, hits=hits, record_s=record_s, noise_ratio=noise_ratio,
                                       seed=seed, excitation=excitation))
    return {**identify_file(desc, uff_path, speed_rpm).to_dict(), "uff": str(uff_path)}


def point_file_name(speed_rpm: float) -> str:
    """``points/<rpm>.json`` name of a speed at 1e-3 rpm resolution (what resume matches on)."""
    return f"{speed_rpm:011.3f}rpm.json"


def run_spin_sweep(desc: Description, speeds_rpm: Sequence[float], directory: Path, *, hits: int, record_s: float,
                   noise_ratio: float | None, seed: int, excitation: str = "hammer", executor=None,
                   resume: bool = False, progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Every speed's :func:`spin_point`, in parallel on ``executor`` (None: in this process).

    Each finished speed is written at once to ``directory/points/<rpm>.json`` (its UFF to
    ``directory/uff/<rpm>.uff``); with ``resume`` the speeds already written are read back
    instead of run again. Returns the points in speed order.
    """
    import json
    from concurrent.futures import as_completed

    from comparisons.results.jsonio import write_json

    pts_dir, uff_dir = directory / "points", directory / "uff"
    pts_dir.mkdir(parents=True, exist_ok=True)
    uff_dir.mkdir(parents=True, exist_ok=True)
    done: dict[float, dict] = {}
    todo = []
    for s in speeds_rpm:
        f = pts_dir / point_file_name(s)
        if resume and f.is_file():
            try:
                done[float(s)] = json.loads(f.read_text(encoding="utf-8"))
                continue
            except (OSError, json.JSONDecodeError) as exc:
                raise SpinTestError(f"--resume: {f}: cannot be read back ({exc}); delete it to run the speed again") from exc
        todo.append(float(s))
    total, finished = len(speeds_rpm), len(done)
    if progress is not None:
        progress(finished, total)

    def store(s: float, payload: dict) -> None:
        nonlocal finished
        write_json(pts_dir / point_file_name(s), payload)
        done[s] = payload
        finished += 1
        if progress is not None:
            progress(finished, total)

    kw = dict(hits=hits, record_s=record_s, noise_ratio=noise_ratio, seed=seed, excitation=excitation)
    if executor is None:
        for s in todo:
            store(s, spin_point(desc, s, str(uff_dir / point_file_name(s).replace(".json", ".uff")), **kw))
    else:
        futs = {executor.submit(spin_point, desc, s, str(uff_dir / point_file_name(s).replace(".json", ".uff")),
                                **kw): s for s in todo}
        for fut in as_completed(futs):
            store(futs[fut], fut.result())
    return [done[float(s)] for s in sorted(set(float(x) for x in speeds_rpm))]


def plan_rows(points: Sequence[dict], *, hits: int, record_s: float, excitation: str = "hammer") -> list[dict]:
    """Planning the rig test from the identified std's scaling, one row per speed.

    The jackknife std of independent hits scales as 1/sqrt(hits) (at a fixed record
    length), so ``n`` hits give ``std_n = std * sqrt(hits / n)``. A decided verdict needs
    |leading| > 3 std_n; rejecting the flipped-gyroscope model needs
    |predicted_flipped - leading| > 3 std_n + MODEL_TOL_1_S (never, if the two models are closer
    than the tolerance). Inside a band the response grows by exp(Re rho t) during a record.
    Ambient (one record per speed): the std of a stationary response's estimate scales as
    1/sqrt(record length) (output-only damping estimates, relative std ~ 1/sqrt(2 zeta omega
    T)), so ``record_s_for_target`` = T (3 std / :data:`AMBIENT_TARGET_1_S`)^2 is the record
    for +-0.05 1/s at 3 std, and ``record_s_for_verdict`` / ``record_s_to_reject_flipped``
    the same with the margins above. Inside a band the response grows and the std falls
    faster than 1/sqrt(T) (measured on the linear model at 1299.2855 rpm: 0.0117, 0.0017,
    0.0004 1/s at 15, 30, 58 s), so there these lengths are upper bounds, and the growth
    factor over the record says whether the rig survives it. No length is shorter than the
    shortest record the identification accepts (:func:`ambient_min_periods` periods).
    """
    rows = []
    for p in points:
        lead, std = float(p["leading"]["real_1_s"]), float(p["leading"]["std_1_s"])
        flipped = next((m for m in p["models"] if m["name"] == "flipped_gyroscopic"), None)

        def need(margin: float) -> int | None:
            if margin <= 0:
                return None
            return max(MIN_HITS, math.ceil(hits * (VERDICT_SIGMAS * std / margin) ** 2))

        gap = abs(flipped["predicted_leading_1_s"] - lead) - MODEL_TOL_1_S if flipped else -1.0
        row = {"speed_rpm": float(p["speed_rpm"]), "leading_1_s": lead, "std_1_s": std,
               "hits_for_verdict": need(abs(lead)), "hits_to_reject_flipped": need(gap),
               "growth_per_record": math.exp(max(lead, 0.0) * record_s)}
        if excitation == "ambient":

            shortest = ambient_min_periods() * 30.0 / float(p["speed_rpm"])  # T_P = pi / omega = 30 / rpm

            def need_s(margin: float) -> float | None:
                return None if margin <= 0 else max(shortest, record_s * (VERDICT_SIGMAS * std / margin) ** 2)

            row["hits_for_verdict"] = row["hits_to_reject_flipped"] = None
            row.update(record_s_for_target=need_s(AMBIENT_TARGET_1_S), record_s_for_verdict=need_s(abs(lead)),
                       record_s_to_reject_flipped=need_s(gap))
        rows.append(row)
    return rows
