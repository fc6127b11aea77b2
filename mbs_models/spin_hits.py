"""A spin test on the multibody model: hammer hits on the tube while the rotor turns at constant speed.

What a test engineer does to measure whether the rotor is stable at a speed: run it at
that speed, hit the rotor end with an instrumented hammer (several times, at whatever rotor
angle the blow happens to meet, alternately horizontal and vertical), and record the
accelerometers, the hammer force and the rotor angle. This module makes those records on
the Exudyn model; the identification is the test lab's
(:mod:`comparisons.testlab.periodic_id`), so simulated and measured tests go through the
same code.

One run per hit. The rotor spins at psi(t) = psi_0 + omega t (the velocity-level drive of
:class:`mbs_models.exudyn_model.Drive`), the tube starts at rest (no unbalance: the rig's
synchronous response is not part of the free decay, see ``docs/spintest.md``), and the blow
is the Exudyn symbolic half-sine load of :func:`mbs_models.exudyn_model.add_point_force`
at t = 0 (no Python in the solver loop). A random psi_0 is the rotor angle the blow meets.
The pre-trigger before the blow is zeros: the model is exactly at rest there, and its rotor
angle is psi_0 + omega t for t < 0.

Integration: generalized alpha, index 3, spectral radius 0.9 (the rotating runs' solver of
:data:`mbs_models.experiments.OPERATION_SOLVER`, which says why) at ``oversampling`` steps
per rig sample; the records are low-pass filtered and decimated to the rig's rate by a
zero-phase FIR (a test-lab ADC's anti-aliasing), the same for force and responses. Its
numerical damping is O((omega h)^3) ~ 1e-6 of the first modes' at 4 x 2048 Hz.

Ambient test (:func:`simulate_ambient`): one run at constant speed under a stationary
random force at the rotor end in y and z, for the output-only identification.

Nothing here uses the linear package's rotor terms, periodic matrices or stability code.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import signal

from physical_description import Description

from . import exudyn_model as em
from .coordinate_map import PLANE_HORIZONTAL, PLANE_VERTICAL
from .experiments import HAMMER_PEAK_N, OPERATION_SOLVER, PRETRIGGER_S, ExperimentInputError

__all__ = ["SpinHit", "AmbientRecord", "SPIN_OVERSAMPLING", "AMBIENT_CORNER_HZ", "AMBIENT_RMS_N", "band_limited_noise",
           "simulate_spin_hits", "simulate_ambient"]

#: Integration steps per rig sample (8192 Hz at 2048 Hz): the generalized-alpha period error
#: (omega h)^2 / 12 is 2e-5 at the 20 Hz first modes, and the 1 ms pulse spans 8 steps.
SPIN_OVERSAMPLING = 4
#: Decimating FIR order per decimation factor (scipy's default for ftype="fir" is 20 x factor).
FIR_PER_FACTOR = 20
_PLANES = (PLANE_HORIZONTAL, PLANE_VERTICAL)


@dataclass(frozen=True)
class SpinHit:
    """The records of one hit at the rig's sample rate (clean: noise is the caller's).

    Attributes
    ----------
    plane : 0 horizontal (y), 1 vertical (z) blow.
    rotor_angle_rad : psi at the blow, rad (in [0, 2 pi)).
    times_s : (n,) sample times, s (0 = the blow; starts at -pretrigger).
    acceleration_m_s2 : (s, 2, n) accelerations at the stations (sensor, direction y / z).
    force_n : (n,) hammer force, N.
    psi_rad : (n,) rotor angle, rad.
    n_steps : integration steps.
    wall_time_s : solver wall time, s.
    """

    plane: int
    rotor_angle_rad: float
    times_s: np.ndarray
    acceleration_m_s2: np.ndarray
    force_n: np.ndarray
    psi_rad: np.ndarray
    n_steps: int
    wall_time_s: float


#: Corner of the ambient force's low-pass, Hz: above the first bending modes (16-22 Hz) and
#: their lower parametric combinations (up to ~60 Hz at the glider's speeds). A 4th-order
#: Butterworth on white noise has a correlation time of a few ms, far below one period
#: T_P >= 12 ms, so the lifted force is white across periods (what the covariance-driven
#: identification assumes at lags >= 1 period); an FFT brick-wall band would leave sinc
#: tails of the correlation decaying only as 1/lag.
AMBIENT_CORNER_HZ = 100.0
#: RMS of each ambient force, N: small enough that the growing response at a band peak
#: (x350 over 60 s at +0.0975 1/s) stays in the linear range (at 1 N the tip reached ~6 cm of
#: amplitude and the growth rate fell by 15 % over the record: the model's geometric
#: nonlinearity); the identification is scale-free and the noise is relative.
AMBIENT_RMS_N = 0.01


@dataclass(frozen=True)
class AmbientRecord:
    """A constant-speed run under random forces at the rotor end (clean; noise is the caller's).

    Attributes
    ----------
    times_s : (n,) sample times, s.
    acceleration_m_s2 : (s, 2, n) accelerations at the stations.
    force_n : (2, n) the forces in y and z, N.
    psi_rad : (n,) rotor angle, rad.
    n_steps, wall_time_s : integration steps and solver wall time.
    """

    times_s: np.ndarray
    acceleration_m_s2: np.ndarray
    force_n: np.ndarray
    psi_rad: np.ndarray
    n_steps: int
    wall_time_s: float


def band_limited_noise(n: int, step_s: float, corner_hz: float, rms: float,
                       rng: np.random.Generator) -> np.ndarray:
    """(n,) stationary Gaussian noise: white noise through a 4th-order Butterworth low-pass, RMS ``rms``.

    The filter starts from its steady state for the first sample (no switch-on transient).
    """
    sos = signal.butter(4, corner_hz, fs=1.0 / step_s, output="sos")
    w = rng.standard_normal(n + 4096)
    x = signal.sosfilt(sos, w)[4096:]  # 4096 steps (>= 0.25 s) settle the filter's start
    return rms * x / np.sqrt(np.mean(x**2))


def simulate_ambient(desc: Description, speed_rpm: float, *, record_s: float, rng: np.random.Generator,
                     rms_force_n: float = AMBIENT_RMS_N, sensors: Sequence[dict] | None = None,
                     oversampling: int = 2, corner_hz: float = AMBIENT_CORNER_HZ) -> AmbientRecord:
    """Constant speed, a band-limited random force in y and z at the rotor end.

    The forces are stationary Gaussian noise low-passed at ``corner_hz`` (independent in y
    and z, RMS ``rms_force_n``: :func:`band_limited_noise`), held over each step and applied
    to the tip's displacement coordinates by one ``LoadCoordinate`` per direction whose value
    a pre-step user function sets from the table. This is the one Python callback in a
    solver loop of the project, and why: a symbolic user function cannot index a table
    (``exudyn.symbolic.Vector`` takes only a Python int), and a random process written as a
    symbolic sum of sines needs ~1000 lines to look random over a minute (a few lines are not
    random: each line's response is an undamped sinusoid, which an output-only
    identification takes for an undamped mode). ``benchmarks/bench_spintest.py`` measures
    the callback against the same loads held constant. The tube starts at rest; the caller
    drops the start-up transient. ``oversampling`` 2 (4096 Hz steps, every 2nd kept): the
    force is 24 dB per octave down above its corner, so little is left to alias at 1024 Hz.
    """
    import exudyn.itemInterface as eii

    omega = em.speed_rad_s(em.check_speed_rpm(speed_rpm))
    if not (math.isfinite(record_s) and record_s > 0):
        raise ExperimentInputError(f"record_s = {record_s!r}: must be a finite number > 0")
    rig = desc.rig
    sens = tuple({"name": str(s["name"]), "x_m": float(s["x_m"])} for s in (rig.sensors if sensors is None
                                                                                 else sensors))
    ov = int(oversampling)
    fs = float(rig.sample_rate_hz)
    h = 1.0 / (fs * ov)
    n = int(round(record_s / h))
    drive = em.Drive(em.DRIVE_CONSTANT_SPEED, omega, float(rng.uniform(0.0, 2.0 * math.pi)))
    (handle,) = em.build_copies(desc, drive, [None], accelerations=True)
    bmap = handle.part.layout.beam_map
    table = np.array([band_limited_noise(n + 2, h, corner_hz, rms_force_n, rng) for _ in range(2)])
    loads, signs = [], []
    for i in bmap.tip_displacements:
        node = handle.part.tube_nodes[bmap.tube_node_of_dof[i]]
        mk = handle.mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=bmap.coordinate_of_dof[i]))
        loads.append(handle.mbs.AddLoad(eii.LoadCoordinate(markerNumber=mk, load=0.0)))
        signs.append(float(bmap.sign_of_dof[i]))
    fy, fz = (signs[0] * table[0]).tolist(), (signs[1] * table[1]).tolist()
    ly, lz = loads

    def pre_step(mbs, t):  # the force of the step starting at t (zero-order hold)
        k = int(t / h + 0.5)
        mbs.SetLoadParameter(ly, "load", fy[k])
        mbs.SetLoadParameter(lz, "load", fz[k])
        return True

    handle.mbs.SetPreStepUserFunction(pre_step)
    handle.mbs.Assemble()
    t0 = time.perf_counter()
    run = em.solve(handle, OPERATION_SOLVER, n, h)
    if not run.ok:
        raise em.SimulationError(f"ambient spin test at {speed_rpm:g} rpm: failed at t = {run.t_reached_s:.6g} s of "
                                 f"{n * h:.6g} s: {run.message}") from run.cause
    sl = slice(0, -1, ov)
    acc = np.array([[em.station_response(handle, s["x_m"], p).acceleration_m_s2[sl] for p in _PLANES] for s in sens])
    t = em.station_response(handle, sens[0]["x_m"], 0).times_s[sl]
    force = table[:, : n + 1][:, sl]
    return AmbientRecord(times_s=t, acceleration_m_s2=acc, force_n=force, psi_rad=drive.angle_rad + omega * t,
                         n_steps=n, wall_time_s=time.perf_counter() - t0)


def _decimate(x: np.ndarray, factor: int) -> np.ndarray:
    if factor == 1:
        return np.array(x, dtype=float)
    return signal.decimate(x, factor, n=FIR_PER_FACTOR * factor, ftype="fir", zero_phase=True, axis=-1)


def simulate_spin_hits(desc: Description, speed_rpm: float, rotor_angles_rad: Sequence[float],
                       planes: Sequence[int], *, record_s: float, sensors: Sequence[dict] | None = None,
                       oversampling: int = SPIN_OVERSAMPLING, peak_n: float = HAMMER_PEAK_N,
                       progress=None) -> list[SpinHit]:
    """Hammer hits at the rotor end at constant speed, one run per hit.

    Parameters
    ----------
    desc : the description (its ``rig``: sample rate, pulse length, sensors).
    speed_rpm : constant rotor speed, rpm.
    rotor_angles_rad : psi at each blow, rad.
    planes : plane of each blow (0 y, 1 z), as many as angles.
    record_s : record length after the blow, s.
    sensors : stations ``[{"name", "x_m"}]`` (default ``desc.rig.sensors``).
    oversampling : integration steps per sample.
    peak_n : peak force, N.
    progress : optional callable ``(done, total)`` after each hit.
    """
    omega = em.speed_rad_s(em.check_speed_rpm(speed_rpm))
    angles = [float(a) for a in rotor_angles_rad]
    if len(angles) != len(planes) or not angles:
        raise ExperimentInputError(f"rotor_angles_rad / planes: {len(angles)} angles for {len(planes)} planes")
    if not all(math.isfinite(a) for a in angles) or any(p not in _PLANES for p in planes):
        raise ExperimentInputError("rotor_angles_rad must be finite and planes 0 or 1")
    if not (math.isfinite(record_s) and record_s > 0):
        raise ExperimentInputError(f"record_s = {record_s!r}: must be a finite number > 0")
    if isinstance(oversampling, bool) or int(oversampling) != oversampling or oversampling < 1:
        raise ExperimentInputError(f"oversampling = {oversampling!r}: expected a whole number >= 1")
    ov = int(oversampling)
    rig = desc.rig
    sens = tuple({"name": str(s["name"]), "x_m": float(s["x_m"])} for s in (rig.sensors if sensors is None
                                                                                 else sensors))
    fs, tau = float(rig.sample_rate_hz), float(rig.hammer_pulse_s)
    h = 1.0 / (fs * ov)
    n = int(round(record_s / h))
    pre = int(round(PRETRIGGER_S * fs)) * ov
    layout = em.ModelOptions().layout_for(desc)
    hits = []
    for j, (psi0, plane) in enumerate(zip(angles, planes)):
        drive = em.Drive(em.DRIVE_CONSTANT_SPEED, omega, psi0)
        (handle,) = em.build_copies(desc, drive, [None], accelerations=True, layout=layout)
        keep = em.add_point_force(handle.mbs, handle.part, desc.tube.length_m, int(plane), float(peak_n), tau)
        handle.mbs.Assemble()
        t0 = time.perf_counter()
        run = em.solve(handle, OPERATION_SOLVER, n, h)
        if not run.ok:
            raise em.SimulationError(f"spin test at {speed_rpm:g} rpm, hit {j + 1}: failed at t = "
                                     f"{run.t_reached_s:.6g} s of {n * h:.6g} s: {run.message}") from run.cause
        del keep  # the symbolic load functions had to outlive the run
        acc = np.array([[em.station_response(handle, s["x_m"], p).acceleration_m_s2 for p in _PLANES]
                        for s in sens])
        t = em.station_response(handle, sens[0]["x_m"], 0).times_s
        force = np.where(t < tau, peak_n * np.sin(math.pi * np.minimum(t, tau) / tau), 0.0)
        # pre-trigger of zeros; drop the closing sample (whole decimation blocks)
        acc = np.concatenate([np.zeros(acc.shape[:-1] + (pre,)), acc[..., :-1]], axis=-1)
        force = np.concatenate([np.zeros(pre), force[:-1]])
        a_s, f_s = _decimate(acc, ov), _decimate(force, ov)
        times = (np.arange(a_s.shape[-1]) - pre // ov) / fs
        hits.append(SpinHit(plane=int(plane), rotor_angle_rad=float(psi0 % (2 * math.pi)), times_s=times,
                            acceleration_m_s2=a_s, force_n=f_s, psi_rad=psi0 + omega * times, n_steps=n,
                            wall_time_s=time.perf_counter() - t0))
        if progress is not None:
            progress(j + 1, len(angles))
    return hits
