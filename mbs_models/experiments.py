"""The paper's experiments on the multibody model: tap test, run-up / run-down, steady unbalance run.

Each function builds the Exudyn model from the parts of :mod:`mbs_models.exudyn_model`,
integrates it, and returns what a test rig's data acquisition would record: accelerations
(and, for convenience, displacements) at the sensor stations in both directions, the force
of a hammer or the tachometer angle psi(t), all sampled at the rig's rate. Noise, averaging
and every signal-processing step are the test lab's (:mod:`comparisons.testlab`), applied by
the caller -- so a simulated and a measured test go through the same pipeline.

Nothing here uses the linear package's rotor terms, periodic matrices or stability code:
the rotor's inertia, gyroscopic and periodic terms come out of Exudyn's rigid-body kinematics
as everywhere on the multibody side.

Sampling
--------
The tap test (rotor locked at rest) is integrated with the default trapezoidal rule (no
numerical damping: its identified damping ratios are not polluted); the rotating runs (ramp,
steady unbalance) use generalized alpha, index 3, spectral radius 0.9 (:data:`OPERATION_SOLVER`,
which says why). Its algorithmic damping is O((omega h)^3): ~2.5e-8 as a damping ratio at
omega h = 0.07, the first modes at the ramp's step, far below the structure's zeta = 0.02 --
and no decay rate or damping ratio is measured from those runs (they give 1x amplitudes and
phases). Records are taken at ``oversampling`` steps per sample. The tap test's records are
then low-pass filtered and decimated with a zero-phase FIR (:func:`scipy.signal.decimate`): the
anti-aliasing of a test-lab ADC. Force and responses go through the same filter, so their
ratio (the FRF) is unchanged in the pass band. A hammer record gets a pre-trigger of
:data:`PRETRIGGER_S` of zeros (the model is at rest before the blow), which keeps the
filter's start-up transient away from the pulse.

Why one simulation per hit direction: the model at micrometre amplitudes is linear and
time-invariant at rest, so N hits of the same hammer give N identical records; what differs
between real hits (force level, noise) is added by the caller -- scaling a record by the hit's
force and adding independent noise is exact for this model and N times cheaper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import exudyn as exu
import numpy as np
from scipy import signal

from physical_description import Description
from linear_models.fem import PLANES as DIRECTIONS

from . import exudyn_model as em
from .coordinate_map import PLANE_HORIZONTAL, PLANE_VERTICAL

__all__ = [
    "ExperimentInputError",
    "SampledRecord",
    "RampChunk",
    "RAMP_CHUNKS",
    "RAMP_RESTART_STATE",
    "ramp_chunk_steps",
    "DEFAULT_OVERSAMPLING",
    "OPERATION_SOLVER",
    "TAPTEST_RECORD_S",
    "PRETRIGGER_S",
    "HAMMER_PEAK_N",
    "simulate_hit",
    "simulate_ramp",
    "simulate_steady",
    "steady_record_steps",
]

#: Integration steps per sample. Tap test: 4 x 2048 Hz = 8192 Hz, the trapezoidal period
#: error (omega h)^2 / 12 is 2e-5 at the 20 Hz first mode (the 0.1 % target needs < 1e-3)
#: and the 1 ms pulse is resolved by 8 steps.
DEFAULT_OVERSAMPLING = 4
#: Record length of one hit, s: the first mode (zeta 0.02, 20 Hz) decays by exp(-10) in 4 s,
#: so the boxcar window of the H1 estimate does not leak (a leaking record biases damping up).
TAPTEST_RECORD_S = 4.0
#: Zeros before the blow (the rig's pre-trigger), s; longer than the decimation FIR's half length.
PRETRIGGER_S = 1.0 / 32.0
#: Peak force of the simulated hammer, N (any value: the model is linear; FRFs divide it out).
HAMMER_PEAK_N = 100.0
#: Decimating FIR order per decimation factor (scipy's default for ftype="fir" is 20 x factor).
_FIR_PER_FACTOR = 20
_PLANES = (PLANE_HORIZONTAL, PLANE_VERTICAL)
#: Integrator of the rotating runs (ramp, steady unbalance): generalized alpha, index-3
#: constraints, spectral radius 0.9. Measured at 1340 rpm (33 rpm above the band, where the
#: response is sensitive), 400 steps/rev, 12 s: the default Newmark / index-2 settings let the
#: revolute joint's position-level constraint drift (it is enforced on velocity level only),
#: and the steady 1x amplitude fell by 0.55 %/s (2.3 %/s at 200 steps/rev: ~h^2 t); here it
#: holds at 0.7253 mm to 1e-7 from 4 s on, against the harmonic-balance 0.726 mm. The
#: algorithmic damping of generalized alpha is third order in omega h for resolved modes
#: (omega h <= 0.07 here: < 1e-4 of the structure's zeta = 0.02) and damps only the
#: unresolved high modes, so it does not pollute the response near the first modes.
#: The tap test keeps the default (rotor locked, no spin: nothing drifts; measured 2e-5).
OPERATION_SOLVER = em.SolverSettings(use_newmark=False, use_index2_constraints=False, spectral_radius=0.9)


class ExperimentInputError(ValueError):
    """Bad input to a simulated experiment; the message names the option and its value."""


#: Chunks of a ramp: each is a fresh model started from the previous chunk's end state (every
#: ODE2 coordinate, its rate and its acceleration), so a long ramp shows its progress, and what
#: is finished can be kept and continued from (:func:`simulate_ramp`). Twenty: a tick per 3 s
#: of the default 60 s ramp; a restart costs one model build (~0.05 s).
RAMP_CHUNKS = 20
#: What a chunk's end state holds (stored with kept chunks, so chunks of an older format are
#: not continued from).
RAMP_RESTART_STATE = "ode2 q, q_t, q_tt"


@dataclass(frozen=True)
class SampledRecord:
    """What the rig's data acquisition records, sampled at ``sample_rate_hz``.

    Attributes
    ----------
    sample_rate_hz : Hz.
    times_s : (n,) sample times, s (0 = start of the run; a hammer record starts at -pretrigger).
    sensors : ``({"name", "x_m"}, ...)``, order of the first array axis.
    directions : ``("horizontal", "vertical")``, order of the second axis.
    acceleration_m_s2 : (s, 2, n) accelerations, m/s^2.
    displacement_m : (s, 2, n) displacements, m (the model's, not integrated accelerations).
    force_n : (n,) hammer force, N (None without a hammer).
    tacho_rad : (n,) rotor angle psi(t), rad, from the rotor node (None at rest).
    step_s : integration step, s.
    n_steps : steps integrated.
    wall_time_s : solver wall time, s.
    """

    sample_rate_hz: float
    times_s: np.ndarray
    sensors: tuple
    directions: tuple
    acceleration_m_s2: np.ndarray
    displacement_m: np.ndarray
    force_n: np.ndarray | None
    tacho_rad: np.ndarray | None
    step_s: float
    n_steps: int
    wall_time_s: float

    @property
    def steps_per_second(self) -> float:
        return self.n_steps / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    def to_dict(self) -> dict:
        out = {}
        for k, v in self.__dict__.items():
            out[k] = v.tolist() if isinstance(v, np.ndarray) else list(v) if isinstance(v, tuple) else v
        out["steps_per_second"] = self.steps_per_second
        return out


@dataclass(frozen=True)
class RampChunk:
    """One finished chunk of a ramp: its samples and the state the next chunk starts from.

    Attributes
    ----------
    index, n_chunks : this chunk's number (from 0) and how many the ramp has.
    first_step, last_step : its first and last integration step (global numbering); the last
        is the next chunk's first, whose sample that chunk records.
    times_s : (m,) its sample times, s (global steps first_step, first_step + oversampling, ...
        before last_step; the final chunk includes last_step when it falls on a sample).
    acceleration_m_s2, displacement_m : (s, 2, m) at the stations.
    tacho_rad : (m,) rotor angle psi, rad.
    end_state : (q, q', q'') of every ODE2 coordinate of the model at last_step (Exudyn's
        order): the next chunk's initial state, accelerations included (:func:`simulate_ramp`).
    wall_time_s : solver wall time of the chunk, s.
    """

    index: int
    n_chunks: int
    first_step: int
    last_step: int
    times_s: np.ndarray
    acceleration_m_s2: np.ndarray
    displacement_m: np.ndarray
    tacho_rad: np.ndarray
    end_state: tuple[np.ndarray, np.ndarray, np.ndarray]
    wall_time_s: float


def ramp_chunk_steps(n_steps: int, oversampling: int, n_chunks: int = RAMP_CHUNKS) -> list[int]:
    """Chunk boundaries (global step numbers, first 0, last ``n_steps``), each on a sample.

    Fewer chunks than asked when the ramp has fewer samples than ``n_chunks``.
    """
    n_samples = n_steps // oversampling
    k = max(1, min(int(n_chunks), n_samples))
    bounds = [int(round(i * n_samples / k)) * oversampling for i in range(k)] + [int(n_steps)]
    return sorted(set(bounds))


def _positive(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ExperimentInputError(f"{name} = {value!r}: expected a number") from exc
    if not math.isfinite(v) or v <= 0:
        raise ExperimentInputError(f"{name} = {value!r}: must be a finite number > 0")
    return v


def _whole(name: str, value: Any, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ExperimentInputError(f"{name} = {value!r}: expected a whole number >= {low}")
    return int(value)


def _sensors(desc: Description, sensors: Sequence[dict] | None) -> tuple:
    sens = tuple({"name": str(s["name"]), "x_m": float(s["x_m"])} for s in (desc.rig.sensors if sensors is None
                                                                                 else sensors))
    if not sens:
        raise ExperimentInputError("sensors: need at least one station")
    return sens


def _run(handle: em.ModelHandle, n_steps: int, step_s: float, what: str,
         solver: em.SolverSettings | None = None, given_accelerations: bool = False) -> em.RunStatus:
    run = em.solve(handle, solver or em.SolverSettings(), n_steps, step_s, given_accelerations=given_accelerations)
    if not run.ok:
        raise em.SimulationError(f"{what}: failed at t = {run.t_reached_s:.6g} s of {n_steps * step_s:.6g} s: "
                                 f"{run.message}") from run.cause
    return run


def _stations(handle: em.ModelHandle, sensors: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, displacement (s, 2, n), acceleration (s, 2, n)) of every stored step."""
    disp, acc, times = [], [], None
    for s in sensors:
        rows = [em.station_response(handle, s["x_m"], p) for p in _PLANES]
        times = rows[0].times_s
        disp.append([r.displacement_m for r in rows])
        acc.append([r.acceleration_m_s2 for r in rows])
    return times, np.array(disp), np.array(acc)


def _decimate(x: np.ndarray, factor: int) -> np.ndarray:
    """Anti-aliasing low-pass + every ``factor``-th sample (zero phase); identity for factor 1."""
    if factor == 1:
        return np.array(x, dtype=float)
    return signal.decimate(x, factor, n=_FIR_PER_FACTOR * factor, ftype="fir", zero_phase=True, axis=-1)


def _spin(handle: em.ModelHandle) -> np.ndarray:
    """psi(t) of every stored step from the rotor node's first Tait-Bryan angle, rad."""
    return np.asarray(handle.mbs.GetSensorStoredData(handle.sensors["spin"]))[:, 4]


# --------------------------------------------------------------------------- tap test
def simulate_hit(desc: Description, plane: int, *, blade_angle_rad: float | None = None,
                 sensors: Sequence[dict] | None = None, hit_x_m: float | None = None,
                 record_s: float = TAPTEST_RECORD_S, oversampling: int = DEFAULT_OVERSAMPLING,
                 peak_n: float = HAMMER_PEAK_N) -> SampledRecord:
    """One hammer blow on the non-rotating model: rotor at rest at the blade angle, half-sine at the tip.

    Parameters
    ----------
    desc : physical description (its ``rig`` gives sample rate, pulse length, blade angle, sensors).
    plane : 0 horizontal (y), 1 vertical (z) hit.
    blade_angle_rad : rotor angle at rest (default ``desc.rig.blade_angle_deg``).
    sensors : stations ``[{"name", "x_m"}]`` (default ``desc.rig.sensors``).
    hit_x_m : hammer station (default the tip, x = length_m).
    record_s : record length after the blow, s.
    oversampling : integration steps per sample.
    peak_n : peak hammer force, N.

    Returns
    -------
    SampledRecord : clean (noise-free) accelerations and the force, with the pre-trigger.
    """
    if plane not in _PLANES:
        raise ExperimentInputError(f"plane = {plane!r}: expected 0 (horizontal) or 1 (vertical)")
    rig = desc.rig
    psi0 = math.radians(rig.blade_angle_deg) if blade_angle_rad is None else float(blade_angle_rad)
    if not math.isfinite(psi0):
        raise ExperimentInputError(f"blade_angle_rad = {blade_angle_rad!r}: must be finite")
    sens = _sensors(desc, sensors)
    ov = _whole("oversampling", oversampling)
    fs = _positive("rig.sample_rate_hz", rig.sample_rate_hz)
    tau = _positive("rig.hammer_pulse_s", rig.hammer_pulse_s)
    x_hit = desc.tube.length_m if hit_x_m is None else float(hit_x_m)
    h = 1.0 / (fs * ov)
    n = int(round(_positive("record_s", record_s) / h))
    (handle,) = em.build_copies(desc, em.Drive(em.DRIVE_FIXED_ANGLE, 0.0, psi0), [None], accelerations=True)
    keep = em.add_point_force(handle.mbs, handle.part, x_hit, plane, float(peak_n), tau)
    handle.mbs.Assemble()
    run = _run(handle, n, h, f"tap test ({'horizontal' if plane == 0 else 'vertical'} hit)")
    del keep  # the symbolic load functions had to outlive the run
    t, _, acc = _stations(handle, sens)
    force = np.where(t < tau, peak_n * np.sin(math.pi * np.minimum(t, tau) / tau), 0.0)
    pre = int(round(PRETRIGGER_S * fs)) * ov
    # drop the closing sample so the record has a whole number of samples per decimation block
    acc = np.concatenate([np.zeros(acc.shape[:-1] + (pre,)), acc[..., :-1]], axis=-1)
    force = np.concatenate([np.zeros(pre), force[:-1]])
    a_s, f_s = _decimate(acc, ov), _decimate(force, ov)
    times = (np.arange(a_s.shape[-1]) - pre // ov) / fs
    return SampledRecord(sample_rate_hz=fs, times_s=times, sensors=sens, directions=tuple(DIRECTIONS),
                         acceleration_m_s2=a_s, displacement_m=np.full_like(a_s, np.nan), force_n=f_s,
                         tacho_rad=None, step_s=h, n_steps=n, wall_time_s=run.wall_time_s)


# --------------------------------------------------------------------------- operation
def _operating_record(desc: Description, drive: em.Drive, n_steps: int, h: float, oversampling: int,
                      sensors: tuple, unbalance_kg_m: float, two_per_rev_n: float, what: str,
                      sample_rate_hz: float) -> SampledRecord:
    (handle,) = em.build_copies(desc, drive, [None], accelerations=True, unbalance_kg_m=float(unbalance_kg_m))
    keep = ()
    if two_per_rev_n:
        keep = em.add_two_per_rev_force(handle.mbs, handle.part, drive, float(two_per_rev_n))
        handle.mbs.Assemble()
    run = _run(handle, n_steps, h, what, OPERATION_SOLVER)
    del keep  # the symbolic load functions had to outlive the run
    t, disp, acc = _stations(handle, sensors)
    psi = _spin(handle)
    sl = slice(0, None, oversampling)
    return SampledRecord(sample_rate_hz=float(sample_rate_hz), times_s=t[sl], sensors=sensors,
                         directions=tuple(DIRECTIONS), acceleration_m_s2=acc[..., sl], displacement_m=disp[..., sl],
                         force_n=None, tacho_rad=psi[sl], step_s=h, n_steps=n_steps, wall_time_s=run.wall_time_s)


def simulate_ramp(desc: Description, from_rpm: float, to_rpm: float, duration_s: float, *,
                  unbalance_kg_m: float | None = None, two_per_rev_n: float = 0.0,
                  sensors: Sequence[dict] | None = None, oversampling: int = 2,
                  blade_angle_rad: float = 0.0, n_chunks: int = RAMP_CHUNKS,
                  done: Sequence[RampChunk] = (),
                  on_chunk: Callable[[RampChunk], None] | None = None) -> SampledRecord:
    """Run-up (``from < to``) or run-down: linear speed ramp, static unbalance, optional 2/rev force.

    The drive prescribes psi(t) = psi_0 + int omega dt through a symbolic user function
    (:data:`mbs_models.exudyn_model.DRIVE_SPEED_RAMP`, no Python in the solver loop). The tube
    starts at rest with the rotor already at ``from_rpm`` (the unbalance transient decays in
    ~1 / (zeta omega_1) = 0.4 s). Records are taken every ``oversampling``-th step (a
    tachometer and accelerometers sampled at the rig's rate; the response above the first
    modes is tiny in operation, so no anti-aliasing filter is applied here -- it would smear
    the start of the record).

    The ramp is integrated in ``n_chunks`` chunks (:func:`ramp_chunk_steps`): each builds the
    model afresh with the drive's speed and angle at the chunk's start (the closed form
    :meth:`~mbs_models.exudyn_model.Drive.angle_at`) and the previous chunk's end state, so a
    chunk depends only on that state and its step numbers: the chunks of an interrupted run
    (``done``, in order) and a continued one give the records of one uninterrupted run bit
    for bit.

    A chunk starts from the previous chunk's positions, velocities and accelerations of all
    ODE2 coordinates (tube and rotor), so the solver does not recompute the accelerations
    (Exudyn's computed initial accelerations leave out the constraints' explicit time
    dependence, here the drive's angular acceleration: restarts from the beam coordinates
    with computed accelerations showed a transient of up to 2 % of a channel's peak
    acceleration after every boundary). What a restart still changes is
    generalized alpha's algorithmic acceleration, which Exudyn starts equal to the
    acceleration (it is not settable through ``SolveDynamic``): against one solve of the whole
    ramp, the chunked records differ by ~1e-4 of a channel's peak acceleration and ~1e-6 of
    its peak displacement (docs/testing.md), far below the rig's noise (1e-2 of the RMS).

    Parameters
    ----------
    from_rpm, to_rpm : speeds, rpm (> 0, different).
    duration_s : ramp duration, s (> 0).
    unbalance_kg_m : U = m e, kg m (default ``desc.rig.unbalance_kg_m``).
    two_per_rev_n : amplitude of a tip force rotating at 2 psi (blade passing), N; 0 = none.
    oversampling : steps per sample (2: h = 1 / 4096 s at the default rate; 1e5 steps for 60 s).
    n_chunks : chunks of the integration (see above).
    done : chunks finished earlier (the first ones, in order), e.g. read back from disk.
    on_chunk : called with each chunk this call finishes (to store it, to show progress).
    """
    start, end = em.check_speed_rpm(from_rpm), em.check_speed_rpm(to_rpm)
    if start == end:
        raise ExperimentInputError(f"from_rpm = to_rpm = {start:g}: a ramp needs two different speeds")
    dur = _positive("duration_s", duration_s)
    u = desc.rig.unbalance_kg_m if unbalance_kg_m is None else float(unbalance_kg_m)
    if not math.isfinite(u) or u < 0:
        raise ExperimentInputError(f"unbalance_kg_m = {unbalance_kg_m!r}: must be >= 0 (kg m)")
    if not math.isfinite(two_per_rev_n):
        raise ExperimentInputError(f"two_per_rev_n = {two_per_rev_n!r}: must be finite (N)")
    ov = _whole("oversampling", oversampling)
    fs = _positive("rig.sample_rate_hz", desc.rig.sample_rate_hz)
    h = 1.0 / (fs * ov)
    drive = em.Drive(em.DRIVE_SPEED_RAMP, em.speed_rad_s(start), float(blade_angle_rad),
                     final_speed_rad_s=em.speed_rad_s(end), ramp_s=dur)
    n = int(round(dur / h))
    what = f"{'run-up' if end > start else 'run-down'} {start:g} -> {end:g} rpm in {dur:g} s"
    bounds = ramp_chunk_steps(n, ov, _whole("n_chunks", n_chunks))
    sens = _sensors(desc, sensors)
    chunks = list(done)
    for i, c in enumerate(chunks):
        if c.index != i or c.n_chunks != len(bounds) - 1 or (c.first_step, c.last_step) != (bounds[i], bounds[i + 1]):
            raise ExperimentInputError(f"done[{i}]: chunk {c.index} of {c.n_chunks} (steps {c.first_step}.."
                                       f"{c.last_step}) is not chunk {i} of this ramp's {len(bounds) - 1}")
    for i in range(len(chunks), len(bounds) - 1):
        state = chunks[-1].end_state if chunks else None
        chunk = _ramp_chunk(desc, drive, i, bounds, h, ov, sens, u, two_per_rev_n, state,
                            f"{what}, chunk {i + 1} of {len(bounds) - 1}")
        chunks.append(chunk)
        if on_chunk is not None:
            on_chunk(chunk)
    cat = np.concatenate
    return SampledRecord(sample_rate_hz=fs, times_s=cat([c.times_s for c in chunks]), sensors=sens,
                         directions=tuple(DIRECTIONS),
                         acceleration_m_s2=cat([c.acceleration_m_s2 for c in chunks], axis=-1),
                         displacement_m=cat([c.displacement_m for c in chunks], axis=-1), force_n=None,
                         tacho_rad=cat([c.tacho_rad for c in chunks]), step_s=h, n_steps=n,
                         wall_time_s=float(sum(c.wall_time_s for c in chunks)))


def _ramp_chunk(desc: Description, drive: em.Drive, index: int, bounds: list[int], h: float, ov: int,
                sensors: tuple, unbalance_kg_m: float, two_per_rev_n: float, state: Any, what: str) -> RampChunk:
    """Chunk ``index`` of the ramp ``drive``: steps bounds[index]..bounds[index + 1] from ``state``."""
    s0, s1 = bounds[index], bounds[index + 1]
    t0, t1 = s0 * h, s1 * h
    w0, dw, tr = drive.speed_rad_s, drive.final_speed_rad_s - drive.speed_rad_s, drive.ramp_s

    def speed(t: float) -> float:
        return w0 + dw * min(t / tr, 1.0)

    # the ramp ends at tr, which can fall inside the last chunk (n h = tr to h / 2): the local
    # drive ramps to tr and holds, as the whole ramp's drive does
    t_end = min(t1, tr)
    local = em.Drive(em.DRIVE_SPEED_RAMP, speed(t0), float(drive.angle_at(t0)), final_speed_rad_s=speed(t_end),
                     ramp_s=t_end - t0)
    (handle,) = em.build_copies(desc, local, [None], accelerations=True, unbalance_kg_m=float(unbalance_kg_m))
    keep = ()
    if two_per_rev_n:
        keep = em.add_two_per_rev_force(handle.mbs, handle.part, local, float(two_per_rev_n))
        handle.mbs.Assemble()
    sd = handle.mbs.systemData
    if state is not None:  # after the last Assemble, which sets the initial state from the nodes
        for values, put in zip(state, (sd.SetODE2Coordinates, sd.SetODE2Coordinates_t, sd.SetODE2Coordinates_tt)):
            put(values.tolist(), exu.ConfigurationType.Initial)
    run = _run(handle, s1 - s0, h, what, OPERATION_SOLVER, given_accelerations=state is not None)
    del keep  # the symbolic load functions had to outlive the run
    _, disp, acc = _stations(handle, sensors)
    psi = _spin(handle)
    final = index == len(bounds) - 2
    local_steps = np.arange(0, s1 - s0 + (1 if final else 0), ov)
    end = tuple(np.array(get(), dtype=float) for get in (sd.GetODE2Coordinates, sd.GetODE2Coordinates_t,
                                                         sd.GetODE2Coordinates_tt))
    return RampChunk(index=index, n_chunks=len(bounds) - 1, first_step=s0, last_step=s1,
                     # C order, as the chunks read back from disk have it: a later FFT or mean then
                     # takes the same path (and rounding) for a resumed and an uninterrupted run
                     times_s=(s0 + local_steps) * h, acceleration_m_s2=np.ascontiguousarray(acc[..., local_steps]),
                     displacement_m=np.ascontiguousarray(disp[..., local_steps]), tacho_rad=psi[local_steps],
                     end_state=end, wall_time_s=run.wall_time_s)


def steady_record_steps(speed_rpm: float, settle_s: float, revolutions: int,
                        steps_per_revolution: int) -> tuple[float, int, int]:
    """(step, total steps, first step of the analysed record) of a constant-speed run.

    The step divides a revolution exactly, and the analysed record is the last ``revolutions``
    whole revolutions after at least ``settle_s`` of settling.
    """
    v = em.check_speed_rpm(speed_rpm)
    rev_s = 60.0 / v
    h = rev_s / _whole("steps_per_revolution", steps_per_revolution, 4)
    n_rev = _whole("revolutions", revolutions)
    n_settle = int(math.ceil(max(float(settle_s), 0.0) / rev_s))
    return h, (n_settle + n_rev) * steps_per_revolution, n_settle * steps_per_revolution


def simulate_steady(desc: Description, speed_rpm: float, *, unbalance_kg_m: float | None = None,
                    settle_s: float = 6.0, revolutions: int = 10, steps_per_revolution: int = 200,
                    sensors: Sequence[dict] | None = None, rotor_angle_rad: float = 0.0) -> SampledRecord:
    """Constant speed with a static unbalance, started at rest, run to steady state.

    Returns the last ``revolutions`` whole revolutions (without the closing sample) at every
    step (``sample_rate_hz`` = 1 / step): what :func:`comparisons.testlab.order_amplitude`
    needs for an exact rectangular window. ``settle_s`` must let the free response die out:
    it decays like exp(-zeta omega_n t) of the least damped mode (6 s at zeta 0.02, 20 Hz:
    exp(-15)); close to an unstable band the decay is slower (the comparison is made outside).
    """
    u = desc.rig.unbalance_kg_m if unbalance_kg_m is None else float(unbalance_kg_m)
    if not math.isfinite(u) or u < 0:
        raise ExperimentInputError(f"unbalance_kg_m = {unbalance_kg_m!r}: must be >= 0 (kg m)")
    h, n, first = steady_record_steps(speed_rpm, settle_s, revolutions, steps_per_revolution)
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, em.speed_rad_s(speed_rpm), float(rotor_angle_rad))
    rec = _operating_record(desc, drive, n, h, 1, _sensors(desc, sensors), u, 0.0,
                            f"steady unbalance run at {float(speed_rpm):g} rpm", 1.0 / h)
    sl = slice(first, n)  # rows 0..n: keep first..n-1 (whole revolutions, no closing sample)
    return SampledRecord(sample_rate_hz=rec.sample_rate_hz, times_s=rec.times_s[sl], sensors=rec.sensors,
                         directions=rec.directions, acceleration_m_s2=rec.acceleration_m_s2[..., sl],
                         displacement_m=rec.displacement_m[..., sl], force_n=None, tacho_rad=rec.tacho_rad[sl],
                         step_s=h, n_steps=n, wall_time_s=rec.wall_time_s)
