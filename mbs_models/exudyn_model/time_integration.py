"""Running the model: :func:`solve` (one ``SolveDynamic``) and :func:`simulate` (build, run, judge, sample).

Exudyn's generalized-alpha solver in its Newmark mode (the trapezoidal rule) with index-2
constraints; step sizes divide the parameter period T_P = pi/omega exactly so that
stroboscopic samples fall on steps.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from physical_description import Description

from .model_handle import ModelHandle, build_copies, default_perturbation
from .model_inputs import SimulationError, check_speed_rpm, speed_rad_s
from .model_layout import ModelLayout
from .run_options import SAMPLE_STROBOSCOPIC, ModelOptions, TimeGrid
from .sensor_readout import beam_history, spin_angle_error, tip_history
from .solver_settings import SolverSettings, quiet_exudyn, quiet_settings
from .spin_drive import DRIVE_CONSTANT_SPEED, Drive

__all__ = ["SimulationResult", "RunStatus", "STROBOSCOPIC_WRITE_SHORTFALL", "solve", "simulate"]


@dataclass(frozen=True)
class SimulationResult:
    """Time response of the multibody model in the linear model's beam coordinates.

    Attributes
    ----------
    speed_rpm, omega_rad_s : rotor speed.
    tube : tube variant.
    parameter_period_s : T_P = pi / omega.
    step_s : time step (T_P / steps_per_period exactly).
    steps_per_period : steps per T_P.
    n_steps : steps taken.
    duration_s : simulated time n_steps * step_s.
    sample : ``"stroboscopic"`` or ``"every_step"``.
    times_s : sample times (k T_P for stroboscopic).
    displacements : (n_samples, n_dof) beam displacements/slopes y (m, rad).
    velocities : (n_samples, n_dof) y' (m/s, rad/s).
    labels : beam DOF names.
    tip_times_s, tip_displacement_m, tip_acceleration_m_s2 : every stored step, (n, 2) (y, z)
        of the tip node (empty if no tip sensors): every step, or only t = k T_P when
        ``stored_every_step`` is False.
    spin_angle_error_rad : max |psi(t) - psi_0 - omega t| over the run.
    initial_amplitude : max |y0| over the displacement-type beam DOFs (m).
    max_amplitude : max |y| over the stored samples (displacement DOFs, m).
    solver : the settings used.
    success, message : solver status.
    wall_time_s : solver wall time; steps_per_second = n_steps / wall_time_s.
    stored_every_step : False if the sensors were written at t = k T_P only
        (``TimeGrid(store_every_step=False)``).
    """

    speed_rpm: float
    omega_rad_s: float
    tube: str
    parameter_period_s: float
    step_s: float
    steps_per_period: int
    n_steps: int
    duration_s: float
    sample: str
    times_s: np.ndarray
    displacements: np.ndarray
    velocities: np.ndarray
    labels: tuple[str, ...]
    tip_times_s: np.ndarray
    tip_displacement_m: np.ndarray
    tip_acceleration_m_s2: np.ndarray
    spin_angle_error_rad: float
    initial_amplitude: float
    max_amplitude: float
    solver: SolverSettings
    success: bool
    message: str
    wall_time_s: float
    stored_every_step: bool = True

    @property
    def tip_stroboscopic_m(self) -> np.ndarray:
        """(n_samples, 2) tip displacement (y, z) at t = k T_P, however the run was stored."""
        return self.tip_displacement_m if not self.stored_every_step else self.tip_displacement_m[::self.steps_per_period]

    @property
    def steps_per_second(self) -> float:
        return self.n_steps / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    @property
    def states(self) -> np.ndarray:
        """(n_samples, 2 n_dof) states x = [y, y']."""
        return np.hstack([self.displacements, self.velocities])

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v = v.tolist()
            elif isinstance(v, SolverSettings):
                v = v.to_dict()
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        out["steps_per_second"] = self.steps_per_second
        return out


@dataclass(frozen=True)
class RunStatus:
    """What the solver did: status, the time it reached and (if Exudyn raised) the cause."""

    ok: bool
    message: str
    t_reached_s: float
    wall_time_s: float
    cause: BaseException | None = None


#: Sensors written once per T_P get the write period T_P (1 - this). Exudyn schedules the
#: next write at the previous *scheduled* time plus the period and writes at the first step
#: at or after it, so a period of exactly T_P skips a step now and then by round-off, and
#: T_P - h/2 drifts by h/2 per write (measured: sample 2 at 1.995 T_P). T_P (1 - 1e-9) wrote
#: exactly at every k T_P (to 3e-14 T_P) for 15-200 periods of 50-400 steps; it stays
#: exact while periods * steps_per_period < 1e9.
STROBOSCOPIC_WRITE_SHORTFALL = 1e-9


def solve(handle: ModelHandle, solver: SolverSettings, n_steps: int, h: float, *,
          write_period_s: float | None = None, given_accelerations: bool = False) -> RunStatus:
    """Run ``SolveDynamic`` for ``n_steps`` steps of ``h``.

    ``given_accelerations``: start from the initial accelerations set in the model
    (``SetODE2Coordinates_tt`` with ``ConfigurationType.Initial``, e.g. a previous run's end
    state) instead of computing them from the equations of motion, which neglect the
    constraints' explicit time dependence (a speed ramp's angular acceleration).

    Sensors are stored every step, or every ``write_period_s`` (the first step at or after
    each scheduled write; see :data:`STROBOSCOPIC_WRITE_SHORTFALL`). Storing the eleven
    sensors every step costs little: 3000 steps at 1290 rpm, CPU time, min of 4 interleaved
    runs on a shared machine: 0.206 s every step, 0.199 s once per T_P, 0.200 s without
    sensors (a first, non-interleaved measurement that suggested 22 % was load noise).
    """
    ss = quiet_settings(solver)
    ti = ss.timeIntegration
    ti.numberOfSteps = n_steps
    ti.endTime = n_steps * h
    ti.startTime = 0.0
    ti.initialStepSize = h
    ti.minimumStepSize = h * 1e-3
    if given_accelerations:
        ti.generalizedAlpha.computeInitialAccelerations = False
        ti.generalizedAlpha.resetAccelerations = False
    # h / 2: every step (Exudyn writes at most once per step)
    ss.solution.sensors.writePeriod = h * 0.5 if write_period_s is None else float(write_period_s)
    mbs = handle.mbs
    t0 = time.perf_counter()
    try:
        with quiet_exudyn():
            ok = bool(mbs.SolveDynamic(ss, showHints=False, showCausingItems=False))
    except Exception as exc:  # noqa: BLE001 - Exudyn raises on singular Jacobians etc.; kept as the cause
        return RunStatus(False, f"Exudyn raised {type(exc).__name__}: {exc}", float(mbs.systemData.GetTime()),
                    time.perf_counter() - t0, exc)
    msg = "ok" if ok else "Newton iteration failed (Exudyn SolveDynamic returned False)"
    return RunStatus(ok, msg, float(mbs.systemData.GetTime()), time.perf_counter() - t0)


def _judge_run(run: RunStatus, times: np.ndarray, disp: np.ndarray, vel: np.ndarray, disp_idx: np.ndarray,
               amp0: float, growth_limit: float, n_steps: int, h: float, stride: int = 1) -> tuple[RunStatus, float]:
    """Turn a finished run into its verdict: record length, finiteness, growth bound. Returns (run, max amplitude).

    ``stride`` : steps between stored rows (1: every step; steps per T_P: once per period).
    """
    n_rows = times.shape[0]
    ok, message, t_reached = run.ok, run.message, run.t_reached_s
    n_expected = n_steps // stride + 1
    if ok and (n_rows != n_expected or np.max(np.abs(times - stride * h * np.arange(n_rows))) > 1e-6 * h):
        ok = False
        message = (f"sensor record has {n_rows} rows, expected one every {stride} step(s) ({n_expected}); "
                   "cannot sample stroboscopically")
    finite = np.all(np.isfinite(disp), axis=1) & np.all(np.isfinite(vel), axis=1)
    if ok and not np.all(finite):
        k = int(np.argmin(finite))
        ok, message, t_reached = False, f"NaN/inf in the response at t = {times[k]:.6g} s", float(times[k])
    max_amp = float(np.nanmax(np.abs(disp[:, disp_idx]))) if n_rows and disp_idx.size else float("nan")
    if ok and amp0 > 0 and max_amp > growth_limit * amp0:
        k = int(np.argmax(np.max(np.abs(disp[:, disp_idx]), axis=1) > growth_limit * amp0))
        ok = False
        message = (f"amplitude grew beyond {growth_limit:g} x the initial {amp0:.3g} m "
                   f"(reached {max_amp:.3g} m) at t = {times[k]:.6g} s")
        t_reached = float(times[k])
    return dataclasses.replace(run, ok=ok, message=message, t_reached_s=t_reached), max_amp


def simulate(desc: Description, speed_rpm: float, grid: TimeGrid, options: ModelOptions | None = None, *,
             initial_beam_state: Any = None, rotor_angle_rad: float = 0.0, layout: ModelLayout | None = None,
             raise_on_failure: bool = True) -> SimulationResult:
    """Time-integrate the multibody model at constant speed.

    Parameters
    ----------
    desc : physical description.
    speed_rpm : rotor speed, rpm (> 0).
    grid : duration, step and what is sampled and stored (:class:`TimeGrid`).
    options : tube, damping, solver, sensors and growth limit (:class:`ModelOptions`);
        None: the defaults (GenericODE2 tube, modal damping, tip sensors).
    initial_beam_state : (y0, ydot0) in the 10 beam coordinates; None: :func:`default_perturbation`.
        For ``tube="beam_elements"`` the beam state is interpolated linearly between the
        fem nodes, or may be given in the tube's own lateral coordinates
        (:func:`beam_tube_linearization` ordering) to start e.g. in an exact mode.
    rotor_angle_rad : psi_0.
    layout : the :class:`ModelLayout` of ``desc`` for ``options`` if the caller runs many
        simulations of one description (built once, :meth:`ModelOptions.layout_for`);
        None: built here.
    raise_on_failure : raise :class:`SimulationError` on failure (else return success=False).

    Raises
    ------
    ModelInputError
        ``speed_rpm <= 0``, a duration that is not a whole number of periods when only
        the periods are stored (:meth:`TimeGrid.steps`), a layout of another description.
    SimulationError
        Newton failure, NaN or amplitude growth beyond the bound (names speed and time).
    """
    opt = ModelOptions() if options is None else options
    v = check_speed_rpm(speed_rpm)
    omega = speed_rad_s(v)
    period = math.pi / omega
    n_per, n_steps = grid.steps(period)
    h = period / n_per
    solver = opt.solver_settings()
    if layout is None:
        layout = opt.layout_for(desc)
    if initial_beam_state is None:
        initial_beam_state = default_perturbation(desc, layout=layout)
    handle = build_copies(desc, Drive(DRIVE_CONSTANT_SPEED, omega, float(rotor_angle_rad)), [initial_beam_state],
                          tube=opt.tube, n_elements=opt.n_elements, include_damping=opt.include_damping,
                          lateral_dashpot_n_s_m=opt.lateral_dashpot_n_s_m, tip_sensors=opt.tip_sensors,
                          node_sensors=True, layout=layout)[0]
    y0, _ = handle.beam_state()  # initial state in the 10 beam coordinates
    disp_idx = handle.beam_map.displacement_dofs
    amp0 = float(np.max(np.abs(y0[disp_idx]))) if disp_idx.size else 0.0
    store_every_step = grid.store_every_step
    write = None if store_every_step else period * (1.0 - STROBOSCOPIC_WRITE_SHORTFALL)
    run = solve(handle, solver, n_steps, h, write_period_s=write)
    times, disp, vel = beam_history(handle)
    run, max_amp = _judge_run(run, times, disp, vel, disp_idx, amp0, opt.growth_limit, n_steps, h,
                              stride=1 if store_every_step else n_per)
    if not run.ok and raise_on_failure:
        raise SimulationError(
            f"multibody simulation at speed_rpm = {v:g} ({opt.tube}, step {h:.4g} s) failed at "
            f"t = {run.t_reached_s:.6g} s of {n_steps * h:.6g} s: {run.message}"
        ) from run.cause
    every = store_every_step and grid.sample == SAMPLE_STROBOSCOPIC  # stored every step, sampled once per T_P
    sel = np.arange(0, times.shape[0], n_per) if every else np.arange(times.shape[0])
    tip_t, tip_d, tip_a = tip_history(handle)
    return SimulationResult(
        speed_rpm=v, omega_rad_s=omega, tube=opt.tube, parameter_period_s=period, step_s=h, steps_per_period=n_per,
        n_steps=n_steps, duration_s=n_steps * h, sample=grid.sample,
        times_s=(np.round(times[sel] / h) * h).astype(float) if run.ok else times[sel],
        displacements=disp[sel], velocities=vel[sel], labels=handle.beam_map.labels,
        tip_times_s=tip_t, tip_displacement_m=tip_d, tip_acceleration_m_s2=tip_a,
        spin_angle_error_rad=spin_angle_error(handle), initial_amplitude=amp0, max_amplitude=max_amp,
        solver=solver, success=run.ok, message=run.message, wall_time_s=run.wall_time_s,
        stored_every_step=bool(store_every_step),
    )
