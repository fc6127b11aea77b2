"""The paper's experiments end to end: simulate (multibody), process (test lab), compare (linear model).

No argparse here (the commands are :mod:`comparisons.cli.rig`); each ``run_*`` returns
a result with ``payload`` (the JSON the command prints / writes, keys as the results schema defines them)
and whatever the files need.

* :func:`run_taptest` (paper Sec. 2.2, Fig. 3): hammer blows on the rotor-at-rest model
  (:func:`mbs_models.experiments.simulate_hit`), hits = the clean record scaled by each
  hit's force plus independent seeded noise, H1 + coherence, LSCF/LSFD (sdypy-EMA), next to
  the linear model's modes at rest **with** dM(psi0) (:func:`linear_models.calibration.modes_at_blade_angle`).
  Or the same identification on a measured UFF file.
* :func:`run_runup` (Sec. 2.3, Fig. 4): the ramp, order analysis (window-averaged speed from
  the tachometer), 1x peaks next to the linear 1x critical speeds, and the linear amplification
  through the unstable bands along the same profile (:mod:`linear_models.ramp`). The ramp is
  integrated in chunks (:data:`mbs_models.experiments.RAMP_CHUNKS`); with a ``chunk_dir`` each
  finished chunk is kept on disk (:class:`RampChunkStore`) and ``resume`` continues from them,
  bit for bit the records of one uninterrupted run.
* :func:`run_forced`: the linear steady unbalance response (:mod:`linear_models.forced`), and with
  ``mbs`` the multibody run at constant speed to steady state, 1x amplitude and phase per station,
  judged against the harmonic balance by :func:`comparisons.harness.verdicts.judge_forced`.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from physical_description import Description

from comparisons.harness.verdicts import judge_forced
from comparisons.results.jsonio import finite_json
from comparisons.testlab import (
    add_measurement_noise,
    frf_to_records,
    h1_estimate,
    identify_modes,
    order_amplitude,
    order_analysis,
    read_uff58,
    records_to_frf,
)
from comparisons.testlab.orders import DIRECTIONS
from comparisons.testlab.uff import DIRECTION_CODES

__all__ = [
    "ExperimentError",
    "check_planes_decoupled",
    "PLANE_FRACTION_TOL",
    "TapTestRun",
    "run_taptest",
    "taptest_from_uff",
    "RunupRun",
    "RampChunkStore",
    "RUNUP_CHUNK_DIR",
    "run_runup",
    "run_forced",
    "HIT_FORCE_SPREAD",
    "FRF_STORED_MAX_HZ",
    "BAND_HALF_WIDTH_OF_SPLIT",
]

#: Relative standard deviation of the hammer's peak force from hit to hit (a hand-held hammer).
HIT_FORCE_SPREAD = 0.1
#: FRF lines stored in the payload (for the figure): up to this frequency, Hz (the first
#: bending pair sits at ~20 Hz, the second beyond 100 Hz).
FRF_STORED_MAX_HZ = 80.0
#: Search band of each identified mode: +- this fraction of the relative gap between the two
#: first model modes (4 % at blade angle 0), so the bands of the pair never overlap.
BAND_HALF_WIDTH_OF_SPLIT = 0.45
#: Largest search band half-width (relative) when the model pair is far apart.
MAX_BAND_HALF_WIDTH = 0.1
#: Waterfall lines stored for the figure: up to this multiple of the highest 1x frequency.
WATERFALL_MAX_ORDER = 2.5
#: Speeds at which the linear whirl frequencies are tabulated for the waterfall overlay.
WHIRL_LINE_SPEEDS = 41
#: Whirl modes (forward and backward each) overlaid on the waterfall.
WHIRL_LINE_MODES = 1
#: Order-analysis window, s: 1 Hz resolution, and the speed changes by ~37 rpm inside it
#: at the paper's 36.7 rpm/s (the 1x line moves by 0.6 Hz: within the main lobe).
RUNUP_WINDOW_S = 1.0
#: Largest share of the other plane in a model mode at rest for a per-plane calibration from a
#: tap test (blade angle within ~18 deg of 0 or 90 deg; see :func:`check_planes_decoupled`).
PLANE_FRACTION_TOL = 0.1
#: Overlap of neighbouring order-analysis windows (the test lab's default).
RUNUP_OVERLAP = 0.75
#: Folder of ``runup --out DIR`` that keeps the finished chunks of the ramp until the results
#: are written (``--resume`` reads them back; removed after a complete run).
RUNUP_CHUNK_DIR = "runup_chunks"
#: Shortest ramp, s: one analysis window plus one hop, so the record holds two whole windows
#: (the order analysis needs a complete window; a peak needs more than one speed).
MIN_RUNUP_DURATION_S = RUNUP_WINDOW_S * (2.0 - RUNUP_OVERLAP)


class ExperimentError(ValueError):
    """Bad input to an experiment (the message names the option or file and the value)."""


def check_planes_decoupled(taptest: dict, source: str) -> None:
    """Refuse a tap test whose model modes are not (near) single-plane, for per-plane calibration.

    Away from blade angles 0 and 90 deg the first pair's mode shapes are diagonal, so the
    modes identified per hit direction no longer belong to one plane each (measured at 45 deg:
    -4.5e-4 / +2.2e-4 frequency errors against the model; at 30 deg, fractions 0.76 / 0.26,
    none beyond the 0-deg -1.8e-5). Each model mode's ``horizontal_fraction`` must lie within
    :data:`PLANE_FRACTION_TOL` of 0 or 1; a results file without it (older) is judged by the
    blade angle, whose diagonal share is min(sin^2, cos^2) of it.
    """
    angle = float(taptest["blade_angle_deg"])
    fr = [m.get("horizontal_fraction") for m in taptest.get("model_modes", [])]
    if not fr or any(f is None for f in fr):
        fr = [math.cos(math.radians(angle)) ** 2]
    worst = max(min(f, 1.0 - f) for f in fr)
    if worst > PLANE_FRACTION_TOL:
        raise ExperimentError(
            f"{source}: blade angle {angle:g} deg: the model's first modes are diagonal (a {worst:.0%} share in the "
            f"other plane, above {PLANE_FRACTION_TOL:.0%}), so the modes identified per hit direction do not belong "
            "to one plane each and a per-plane calibration would mislabel them; tap-test at a blade angle near 0 "
            "or 90 deg")


def _labels(sensors: Sequence[dict]) -> list[str]:
    return [f"{s['name']}/{d}" for s in sensors for d in DIRECTIONS]


# --------------------------------------------------------------------------- tap test
def _search_bands(model_modes) -> list[tuple[float, float]]:
    f = [m.frequency_hz for m in model_modes]
    gap = abs(f[1] - f[0]) / min(f)
    half = min(MAX_BAND_HALF_WIDTH, BAND_HALF_WIDTH_OF_SPLIT * gap) if gap > 0 else MAX_BAND_HALF_WIDTH
    return [(x * (1 - half), x * (1 + half)) for x in f]


def _mode_rows(modes) -> list[dict]:
    """JSON rows of identified or model modes (a model mode also gives its ``horizontal_fraction``)."""
    rows = []
    for m in modes:
        r = {"plane": m.plane, "frequency_hz": float(m.frequency_hz), "damping_ratio": float(m.damping_ratio)}
        if getattr(m, "horizontal_fraction", None) is not None:
            r["horizontal_fraction"] = float(m.horizontal_fraction)
        rows.append(r)
    return rows


def _compare_modes(modes: list[dict], model: list[dict]) -> list[dict]:
    ref = {m["plane"]: m for m in model}
    out = []
    for m in modes:
        r = ref.get(m["plane"])
        if r is None:
            continue
        out.append({"plane": m["plane"], "frequency_rel_error": m["frequency_hz"] / r["frequency_hz"] - 1.0,
                    "damping_rel_error": m["damping_ratio"] / r["damping_ratio"] - 1.0})
    return out


def _hits(clean_force: np.ndarray, clean_acc: np.ndarray, hits: int, noise_ratio: float,
          rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(force (hits, n), responses (hits, outputs, n)): each hit scaled by its force, own noise."""
    flat = clean_acc.reshape(-1, clean_acc.shape[-1])
    scale = 1.0 + HIT_FORCE_SPREAD * rng.standard_normal(hits)
    f = np.array([add_measurement_noise(s * clean_force, noise_ratio, rng) for s in scale])
    x = np.array([add_measurement_noise(s * flat, noise_ratio, rng) for s in scale])
    return f, x


@dataclass(frozen=True)
class TapTestRun:
    """A tap test: ``payload`` (results JSON), the UFF records, and the FRF estimates per hit."""

    payload: dict
    uff_records: list = field(default_factory=list)


def _frf_block(est, plane: str, keep: np.ndarray) -> dict:
    h = est.h1[:, keep]
    return {"hit": plane, "freq_hz": est.freq_hz[keep].tolist(), "outputs": list(est.outputs),
            "h1_re": h.real.tolist(), "h1_im": h.imag.tolist(), "coherence": est.coherence[:, keep].tolist(),
            "n_averages": est.n_averages}


def run_taptest(desc: Description, *, blade_angle_deg: float | None = None, hits: int = 5,
                noise_ratio: float | None = None, seed: int = 0,
                progress: Callable[[int, int], None] | None = None) -> TapTestRun:
    """Simulated tap test: horizontal then vertical hit at the tip, ``hits`` averaged, H1, EMA.

    A KeyboardInterrupt during the second direction returns the first with ``"interrupted": true``.
    """
    from linear_models.calibration import modes_at_blade_angle
    from mbs_models.experiments import simulate_hit

    rig = desc.rig
    angle = rig.blade_angle_deg if blade_angle_deg is None else float(blade_angle_deg)
    noise = rig.noise_ratio if noise_ratio is None else float(noise_ratio)
    if not math.isfinite(angle):
        raise ExperimentError(f"--blade-angle-deg = {blade_angle_deg!r}: must be finite")
    if not (math.isfinite(noise) and noise >= 0):
        raise ExperimentError(f"--noise-ratio = {noise_ratio!r}: must be >= 0")
    if isinstance(hits, bool) or int(hits) != hits or hits < 1:
        raise ExperimentError(f"--hits = {hits!r}: must be a whole number >= 1")
    psi0 = math.radians(angle)
    model = modes_at_blade_angle(desc, psi0)
    bands = _search_bands(model)
    rng = np.random.default_rng(seed)
    sensors = rig.sensors
    labels = _labels(sensors)
    modes, frfs, records = [], [], []
    hammer_node = len(sensors) + 1
    interrupted = False
    for p, plane in enumerate(DIRECTIONS):
        try:
            rec = simulate_hit(desc, p, blade_angle_rad=psi0)
        except KeyboardInterrupt:  # keep the direction already done; the caller reports the interrupt
            interrupted = True
            break
        force, resp = _hits(rec.force_n, rec.acceleration_m_s2, int(hits), noise, rng)
        est = h1_estimate(force, resp, rec.sample_rate_hz, outputs=labels, input_label=f"tip/{plane}")
        in_plane = [i for i, lab in enumerate(labels) if lab.endswith("/" + plane)]
        found = identify_modes(est.freq_hz, est.h1[in_plane], [bands[p]], frf_form="accelerance", planes=[plane])
        modes += found
        keep = est.freq_hz <= FRF_STORED_MAX_HZ
        frfs.append(_frf_block(est, plane, keep))
        outs = [(s + 1, d) for s in range(len(sensors)) for d in DIRECTIONS]
        records += frf_to_records(est.freq_hz, est.h1, outputs=outs, reference=(hammer_node, plane))
        records += _time_records(rec, force[0], resp[0], outs, hammer_node, plane)
        if progress:
            progress(p + 1, 2)
    rows = _mode_rows(modes)
    model_rows = _mode_rows(model)
    payload = {
        "sensors": list(sensors), "directions": list(DIRECTIONS), "blade_angle_deg": angle, "hits": int(hits),
        "noise_ratio": noise, "seed": int(seed), "source": "simulated (multibody, rotor at rest)",
        "modes": rows, "model_modes": model_rows, "comparison": _compare_modes(rows, model_rows),
        "search_bands_hz": [list(b) for b in bands], "frf_form": "accelerance", "frf": frfs,
        "interrupted": interrupted,
    }
    return TapTestRun(payload=payload, uff_records=records)


def _time_records(rec, force: np.ndarray, resp: np.ndarray, outs, hammer_node: int, plane: str) -> list[dict]:
    """The first hit's force and accelerations as UFF time records (what the test lab keeps)."""
    t = rec.times_s - rec.times_s[0]
    out = [{"kind": "time", "name": f"force {hammer_node}:{plane}", "response_node": hammer_node,
            "response_dir": DIRECTION_CODES[plane], "x": t, "data": force, "unit": "N"}]
    for i, (node, d) in enumerate(outs):
        out.append({"kind": "time", "name": f"acc {node}:{d} (hit {plane})", "response_node": node,
                    "response_dir": DIRECTION_CODES[d], "reference_node": hammer_node,
                    "reference_dir": DIRECTION_CODES[plane], "x": t, "data": resp[i], "unit": "m/s^2"})
    return out


def taptest_from_uff(desc: Description, path: str | Path, *, blade_angle_deg: float | None = None,
                     frf_form: str = "accelerance") -> TapTestRun:
    """The identification of :func:`run_taptest` on measured FRFs (UFF dataset 58, one group per hit).

    For each reference (hit) direction the FRFs of responses in the same direction are used,
    searched in the band of that plane's model mode at rest (the rig's blade angle).
    """
    from linear_models.calibration import modes_at_blade_angle

    angle = desc.rig.blade_angle_deg if blade_angle_deg is None else float(blade_angle_deg)
    model = modes_at_blade_angle(desc, math.radians(angle))
    bands = _search_bands(model)
    groups = records_to_frf(read_uff58(path), source=str(path))
    code_plane = {v: k for k, v in DIRECTION_CODES.items()}
    modes, frfs = [], []
    for (_, ref_dir), g in sorted(groups.items()):
        plane = code_plane.get(ref_dir)
        if plane is None:
            raise ExperimentError(f"--measured {str(path)!r}: reference direction code {ref_dir} is not 2 (y) or 3 (z)")
        sel = [i for i, (_, d) in enumerate(g["responses"]) if d == ref_dir]
        if not sel:  # the other plane's responses would identify the other mode of the pair
            raise ExperimentError(f"--measured {str(path)!r}: the {plane} hit (reference direction {ref_dir}) has "
                                  f"no {plane} response (direction {ref_dir}); per-direction identification needs one")
        p = DIRECTIONS.index(plane)
        modes += identify_modes(g["freq_hz"], g["frf"][sel], [bands[p]], frf_form=frf_form, planes=[plane])
        keep = g["freq_hz"] <= FRF_STORED_MAX_HZ
        h = g["frf"][:, keep]
        frfs.append({"hit": plane, "freq_hz": g["freq_hz"][keep].tolist(), "outputs": list(g["names"]),
                     "h1_re": h.real.tolist(), "h1_im": h.imag.tolist(), "coherence": None, "n_averages": None})
    rows, model_rows = _mode_rows(modes), _mode_rows(model)
    payload = {
        "sensors": list(desc.rig.sensors), "directions": list(DIRECTIONS), "blade_angle_deg": angle,
        "hits": None, "noise_ratio": None, "seed": None, "source": f"measured ({path})",
        "modes": rows, "model_modes": model_rows, "comparison": _compare_modes(rows, model_rows),
        "search_bands_hz": [list(b) for b in bands], "frf_form": frf_form, "frf": frfs,
    }
    return TapTestRun(payload=payload)


# --------------------------------------------------------------------------- run-up
@dataclass(frozen=True)
class RunupRun:
    """A run-up / run-down: ``payload`` (JSON without the waterfall), ``figure_data`` and UFF records."""

    payload: dict
    figure_data: dict
    uff_records: list = field(default_factory=list)


def _whirl_lines(desc: Description, lo_rpm: float, hi_rpm: float) -> dict:
    from linear_models.campbell import whirl_frequencies_hz

    sp = np.linspace(lo_rpm, hi_rpm, WHIRL_LINE_SPEEDS)
    fw, bw = [], []
    for s in sp:
        w = whirl_frequencies_hz(desc, float(s))
        fw.append(w.forward_hz[:WHIRL_LINE_MODES].tolist())
        bw.append(w.backward_hz[:WHIRL_LINE_MODES].tolist())
    return {"speeds_rpm": sp.tolist(), "forward_hz": fw, "backward_hz": bw}


def _critical(desc: Description) -> dict:
    from linear_models.campbell import critical_speeds

    cs = critical_speeds(desc, 1, n_modes=1)
    return {"forward_1x": cs.first("forward", 0), "backward_1x": cs.first("backward", 0)}


def _ramp_records(rec, sensors) -> list[dict]:
    t = rec.times_s
    out = [{"kind": "time", "name": "tacho psi", "response_node": 0, "response_dir": 1, "x": t,
            "data": rec.tacho_rad, "unit": "rad"}]
    for s, sen in enumerate(sensors):
        for d, dname in enumerate(DIRECTIONS):
            out.append({"kind": "time", "name": f"acc {sen['name']}:{dname}", "response_node": s + 1,
                        "response_dir": DIRECTION_CODES[dname], "x": t, "data": rec.acceleration_m_s2[s, d],
                        "unit": "m/s^2"})
    return out


class RampChunkStore:
    """The finished chunks of one ramp on disk: ``DIR/settings.json`` and ``DIR/chunk_NNN.npz``.

    ``settings`` are the simulation's inputs (description, speeds, duration, forces, chunks);
    chunks are only continued by a run of the same settings. Every file is written to a
    temporary name and renamed, so an interrupt leaves whole chunks only.
    """

    def __init__(self, directory: str | Path, settings: dict):
        self.directory = Path(directory)
        self.settings = json.loads(json.dumps(settings))  # the form it has when read back

    def _chunk_path(self, index: int) -> Path:
        return self.directory / f"chunk_{index:03d}.npz"

    def load(self) -> list:
        """The chunks stored for these settings, in order (none when there are none).

        Raises
        ------
        ExperimentError
            If the stored chunks belong to other settings (names the first that differs).
        """
        from mbs_models.experiments import RampChunk

        meta = self.directory / "settings.json"
        if not meta.is_file():
            return []
        stored = json.loads(meta.read_text(encoding="utf-8"))
        for key in sorted(set(stored) | set(self.settings)):
            if stored.get(key) != self.settings.get(key):
                raise ExperimentError(f"--resume: {self.directory} holds the chunks of another run ({key} = "
                                      f"{stored.get(key)!r} there, {self.settings.get(key)!r} now); run without "
                                      "--resume to start over")
        chunks = []
        while self._chunk_path(len(chunks)).is_file():
            with np.load(self._chunk_path(len(chunks)), allow_pickle=False) as z:
                chunks.append(RampChunk(
                    index=int(z["index"]), n_chunks=int(z["n_chunks"]), first_step=int(z["first_step"]),
                    last_step=int(z["last_step"]), times_s=z["times_s"], acceleration_m_s2=z["acceleration_m_s2"],
                    displacement_m=z["displacement_m"], tacho_rad=z["tacho_rad"],
                    end_state=(z["end_q"], z["end_q_t"], z["end_q_tt"]), wall_time_s=float(z["wall_time_s"])))
        return chunks

    def save(self, chunk) -> None:
        """Write one finished chunk (the settings with the first)."""
        self.directory.mkdir(parents=True, exist_ok=True)
        meta = self.directory / "settings.json"
        if not meta.is_file():
            tmp = meta.with_name("settings.json.tmp")
            tmp.write_text(json.dumps(self.settings, indent=1, sort_keys=True), encoding="utf-8")
            os.replace(tmp, meta)
        path = self._chunk_path(chunk.index)
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("wb") as fh:
            np.savez(fh, index=chunk.index, n_chunks=chunk.n_chunks, first_step=chunk.first_step,
                     last_step=chunk.last_step, times_s=chunk.times_s, acceleration_m_s2=chunk.acceleration_m_s2,
                     displacement_m=chunk.displacement_m, tacho_rad=chunk.tacho_rad, end_q=chunk.end_state[0],
                     end_q_t=chunk.end_state[1], end_q_tt=chunk.end_state[2], wall_time_s=chunk.wall_time_s)
        os.replace(tmp, path)

    def clear(self) -> None:
        """Remove the stored chunks (a complete run's results are written)."""
        shutil.rmtree(self.directory, ignore_errors=True)


def run_runup(desc: Description, from_rpm: float, to_rpm: float, duration_s: float, *,
              unbalance_kg_m: float | None = None, two_per_rev_n: float = 0.0, noise_ratio: float | None = None,
              seed: int = 0, window_s: float = RUNUP_WINDOW_S, band_grid_step_rpm: float | None = None,
              chunk_dir: str | Path | None = None, resume: bool = False, n_chunks: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> RunupRun:
    """Simulated run-up / run-down, its order analysis, and the linear model's view of the same ramp.

    ``chunk_dir``: keep each finished chunk of the ramp there (:class:`RampChunkStore`);
    ``resume``: continue from the chunks found there (else they are replaced). ``progress``
    is called ``(chunks done, chunks)`` after each chunk.
    """
    from linear_models.ramp import DEFAULT_GRID_STEP_RPM, band_amplification, linear_ramp
    from mbs_models.experiments import RAMP_CHUNKS, RAMP_RESTART_STATE, simulate_ramp

    noise = desc.rig.noise_ratio if noise_ratio is None else float(noise_ratio)
    if not (math.isfinite(noise) and noise >= 0):
        raise ExperimentError(f"--noise-ratio = {noise_ratio!r}: must be >= 0")
    min_s = window_s * (2.0 - RUNUP_OVERLAP)
    if not duration_s >= min_s:  # refused before the (long) simulation, not after it
        raise ExperimentError(f"--duration-s = {duration_s!r}: shorter than {min_s:g} s, one order-analysis "
                              f"window of {window_s:g} s plus one hop; the waterfall needs two whole windows")
    times, speeds = linear_ramp(from_rpm, to_rpm, duration_s)
    chunks = RAMP_CHUNKS if n_chunks is None else int(n_chunks)
    store = None
    if chunk_dir is not None:
        store = RampChunkStore(chunk_dir, {
            "description": desc.to_dict(), "from_rpm": float(from_rpm), "to_rpm": float(to_rpm),
            "duration_s": float(duration_s), "unbalance_kg_m": unbalance_kg_m, "two_per_rev_n": float(two_per_rev_n),
            "n_chunks": chunks, "restart_state": RAMP_RESTART_STATE})
        if not resume:
            store.clear()
    done = store.load() if store is not None else []

    def finished(chunk) -> None:
        if store is not None:
            store.save(chunk)
        if progress is not None:
            progress(chunk.index + 1, chunk.n_chunks)

    if progress is not None and done:
        progress(len(done), done[0].n_chunks)
    rec = simulate_ramp(desc, from_rpm, to_rpm, duration_s, unbalance_kg_m=unbalance_kg_m,
                        two_per_rev_n=two_per_rev_n, n_chunks=chunks, done=done, on_chunk=finished)
    rng = np.random.default_rng(seed)
    disp = add_measurement_noise(rec.displacement_m, noise, rng)
    sensors = list(rec.sensors)
    oa = order_analysis(disp, rec.tacho_rad, rec.sample_rate_hz, sensors=sensors, window_s=window_s,
                        overlap=RUNUP_OVERLAP)
    amp = band_amplification(desc, times, speeds, grid_step_rpm=band_grid_step_rpm or DEFAULT_GRID_STEP_RPM)
    ad = amp.to_dict()
    lo, hi = min(from_rpm, to_rpm), max(from_rpm, to_rpm)
    u = desc.rig.unbalance_kg_m if unbalance_kg_m is None else float(unbalance_kg_m)
    payload = {
        "sensors": sensors, "directions": list(DIRECTIONS), "from_rpm": float(from_rpm), "to_rpm": float(to_rpm),
        "duration_s": float(duration_s), "sweep_rate_rpm_s": ad["sweep_rate_rpm_s"], "unbalance_kg_m": u,
        "two_per_rev_n": float(two_per_rev_n), "noise_ratio": noise, "seed": int(seed),
        "order1_peaks": [dict(p) for p in oa.order1_peaks], "critical_speeds_rpm": _critical(desc),
        "band_amplification": ad["band_amplification"], "dwell_s_for_10x": ad["dwell_s_for_10x"],
        "bands": ad["bands"],
        "simulation": {"step_s": rec.step_s, "n_steps": rec.n_steps, "wall_time_s": rec.wall_time_s,
                       "steps_per_second": rec.steps_per_second, "sample_rate_hz": rec.sample_rate_hz},
    }
    fmax = WATERFALL_MAX_ORDER * hi / 60.0
    keep = oa.freq_hz <= fmax
    figure_data = {
        "sensors": sensors, "directions": list(DIRECTIONS), "times_s": oa.times_s.tolist(),
        "speeds_rpm": oa.speeds_rpm.tolist(), "freq_hz": oa.freq_hz[keep].tolist(),
        "waterfall": oa.waterfall[:, :, keep, :].tolist(), "orders": list(oa.orders),
        "order_cuts": oa.order_cuts.tolist(), "window_s": oa.window_s,
        "whirl_lines": _whirl_lines(desc, lo, hi), "order1_peaks": payload["order1_peaks"],
        "critical_speeds_rpm": payload["critical_speeds_rpm"], "bands_rpm": [b["band_rpm"] for b in ad["bands"]],
    }
    return RunupRun(payload=payload, figure_data=figure_data, uff_records=_ramp_records(rec, sensors))


# --------------------------------------------------------------------------- forced response
def run_forced(desc: Description, speeds_rpm: Sequence[float], *, unbalance_kg_m: float | None = None,
               mbs: bool = False, progress: Callable[[int, int], None] | None = None, **steady: Any) -> dict:
    """Linear steady 1x unbalance response versus speed; with ``mbs`` the multibody runs beside it.

    Returns the payload. At unstable speeds the linear response is null and no multibody run is
    made (no steady state exists). A KeyboardInterrupt between speeds returns what is done with
    ``"interrupted": true`` (the speeds not reached stay null).
    """
    from linear_models.forced import unbalance_response

    lin = unbalance_response(desc, speeds_rpm, unbalance_kg_m=unbalance_kg_m)
    payload = finite_json(lin.to_dict())  # null at unstable speeds, as written
    payload["speeds_rpm"] = [float(s) for s in lin.speeds_rpm]
    if not mbs:
        return payload
    from mbs_models.experiments import simulate_steady

    shape = lin.amplitude_m.shape
    m_amp, m_ph = np.full(shape, np.nan), np.full(shape, np.nan)
    wall, interrupted = 0.0, False
    todo = [k for k in range(lin.speeds_rpm.size) if not lin.unstable[k]]
    for j, k in enumerate(todo):
        try:
            rec = simulate_steady(desc, float(lin.speeds_rpm[k]), unbalance_kg_m=lin.unbalance_kg_m, **steady)
        except KeyboardInterrupt:
            interrupted = True
            break
        a = order_amplitude(rec.displacement_m, rec.tacho_rad, 1, psi0_rad=0.0)
        m_amp[:, :, k], m_ph[:, :, k] = np.abs(a), np.degrees(np.angle(a))
        wall += rec.wall_time_s
        if progress:
            progress(j + 1, len(todo))
    judged = judge_forced(lin.amplitude_m, lin.phase_deg, m_amp, m_ph)
    rel, dph = judged.relative_error, judged.phase_error_deg
    payload.update({
        "mbs_amplitude_m": finite_json(m_amp), "mbs_phase_deg": finite_json(m_ph),
        "amplitude_rel_error": finite_json(rel), "phase_error_deg": finite_json(dph),
        "max_amplitude_rel_error": float(np.nanmax(np.abs(rel))) if np.any(np.isfinite(rel)) else None,
        "max_phase_error_deg": float(np.nanmax(np.abs(dph))) if np.any(np.isfinite(dph)) else None,
        "mbs_wall_time_s": wall, "interrupted": interrupted,
        # the harness's verdict per [sensor][direction][speed] and the bounds it used (the report shows them)
        "mbs_verdict": judged.verdict.tolist(), "tolerances": judged.tolerances(),
    })
    return payload
