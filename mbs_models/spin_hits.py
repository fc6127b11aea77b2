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

__all__ = ["SpinHit", "SPIN_OVERSAMPLING", "simulate_spin_hits"]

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
