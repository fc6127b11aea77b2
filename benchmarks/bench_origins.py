"""Band origins of a stability map: ``map_band_origins`` now vs main's, in one run, same maps.

Run:  python benchmarks/bench_origins.py [--repeat 3] [--baseline-ref main]

For the anisotropic tube (EI_z/EI_y = 0.95, the case that counts) and the isotropic default,
the 3 x 4 x 400 Hill map (``rotorstab map``'s default grid) is computed once; then the band
origins of that map are computed by this tree's :mod:`linear_models.band_origin` and by the
baseline (the same file at ``--baseline-ref``, read with ``git show`` and imported as a
sibling module so that it runs on this tree's solvers), alternately, ``--repeat`` times each.
Printed: CPU seconds (process time, the number to compare on a shared machine; wall in
brackets), the ratio baseline / new, and the agreement of the two reports: identical kinds,
modes, whirls, orders, condition labels and verdicts, Campbell crossings and dominant
whirls; the largest differences of peak speed, peak value, crossing speeds and
participation. Then the same comparison for ``band_origin`` of one band (the 1x forward
critical speed of mode 1 at zeta = 0.02) with every mutated model of
:data:`comparisons.harness.findings.MUTATIONS` (validate's mutation origins; the conditions of a
builder's averaged system go through the same root finding). Exit status 1 if the reports
disagree beyond the stated tolerances.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from linear_models import band_origin as new  # noqa: E402
from linear_models.stability_map import stability_map  # noqa: E402
from physical_description import default_description  # noqa: E402

ZETAS = (0.005, 0.02, 0.05)
FACTORS = (0.1, 0.5, 1.0, 2.0)
SPEEDS = np.linspace(300.0, 2500.0, 400)
ANISO = 0.95
ZETA_MUTATIONS = 0.02

# Agreement of the two reports. Both peak searches stop within PEAK_XTOL_RPM of the
# maximiser (main's zoom: bracket <= 0.01 rpm; Newton: step <= 0.005 rpm), so the peaks
# may differ by up to 2 x 0.01 rpm; Re rho is flat there (curvature <= 4e-3 1/s/rpm^2 on
# the glider), so the values, and the Floquet exponent examined there, by ~4e-3 x 0.02^2.
PEAK_RPM_AGREE = 0.02
EXPONENT_ABS_1_S = 1e-6
# Conditions: brentq stops within CONDITION_XTOL_RPM = 1e-6 rpm of the root, the
# interpolated roots are certified to 0.1 x that.
CROSSING_RPM_AGREE = 2e-6
# Energy fractions at two examination speeds <= 0.02 rpm apart (measured: they change by
# ~3e-6 per rpm at the peaks of the glider's bands).
PARTICIPATION_AGREE = 1e-4
# r = |Im rho| / (Omega_P / 2): exactly 0 or 1 at a principal resonance; elsewhere it moves
# with the examination speed like the locking frequency, ~1/(Omega_P/2) per rpm.
RATIO_AGREE = 1e-4


def load_baseline(ref: str):
    """main's band_origin as module ``linear_models._band_origin_baseline`` (relative imports resolve)."""
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{ref}:linear_models/band_origin.py"],
                          check=True, capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / "band_origin_baseline.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("linear_models._band_origin_baseline", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def timed(fn, *a, **k):
    t, c = time.perf_counter(), time.process_time()
    r = fn(*a, **k)
    return r, time.perf_counter() - t, time.process_time() - c


def _labels(o):
    conds = tuple((c.kind, c.modes, c.whirls, c.order, c.consistent) for c in o.conditions)
    camp = tuple((c.whirl, c.mode, c.order, round(c.speed_rpm, 9)) for c in o.campbell_crossings)
    dom = tuple((w, m) for w, m, _ in o.dominant_whirls)
    return (o.band_rpm, o.kind, o.modes, o.whirls, o.order, conds, camp, dom)


def compare(a, b) -> tuple[list[str], dict]:
    """Disagreements (beyond the tolerances) and the largest differences of two MapBandOrigins."""
    bad, worst = [], {"peak_rpm": 0.0, "peak_re": 0.0, "exponent_re": 0.0, "crossing_rpm": 0.0,
                      "participation": 0.0, "ratio": 0.0}
    flat_a = [o for row in a.origins for cell in row for o in cell]
    flat_b = [o for row in b.origins for cell in row for o in cell]
    if len(flat_a) != len(flat_b):
        return [f"band counts differ: {len(flat_a)} vs {len(flat_b)}"], worst
    for x, y in zip(flat_a, flat_b):
        if _labels(x) != _labels(y):
            bad.append(f"band {x.band_rpm}: labels differ:\n  {_labels(x)}\n  {_labels(y)}")
        pairs = [("peak_rpm", x.peak_rpm, y.peak_rpm), ("peak_re", x.peak_real_exponent_1_s, y.peak_real_exponent_1_s),
                 ("exponent_re", x.real_exponent_1_s, y.real_exponent_1_s),
                 ("ratio", x.exponent_imag_over_half_omega_p, y.exponent_imag_over_half_omega_p)]
        pairs += [("crossing_rpm", c.crossing_rpm, d.crossing_rpm) for c, d in zip(x.conditions, y.conditions)]
        pairs += [("participation", c.participation, d.participation) for c, d in zip(x.conditions, y.conditions)]
        for key, u, v in pairs:
            worst[key] = max(worst[key], abs(u - v))
    tol = {"peak_rpm": PEAK_RPM_AGREE, "peak_re": EXPONENT_ABS_1_S, "exponent_re": EXPONENT_ABS_1_S,
           "crossing_rpm": CROSSING_RPM_AGREE, "participation": PARTICIPATION_AGREE, "ratio": RATIO_AGREE}
    bad += [f"max |d {k}| = {worst[k]:.3g} > {tol[k]:g}" for k in tol if not worst[k] <= tol[k]]
    return bad, worst


def compare_mutations(base, desc, band_rpm=(1240.0, 1330.0)) -> bool:
    """band_origin with every mutation builder, new vs baseline; prints one line each, True if all agree."""
    from types import SimpleNamespace

    from comparisons.harness.findings import MUTATIONS

    ok = True
    for name, build in MUTATIONS.items():
        try:
            ob, _, cb = timed(base.band_origin, desc, band_rpm, system_builder=build)
        except base.BandOriginError as exc:  # e.g. no band there for this model
            print(f"   {name:<22} (not compared: {str(exc)[:70]})")
            continue
        on, _, cn = timed(new.band_origin, desc, band_rpm, system_builder=build)
        bad, worst = compare(*(SimpleNamespace(origins=(((o,),),)) for o in (ob, on)))
        print(f"   {name:<22}{ob.kind:<18} cpu {cb:.3f} -> {cn:.3f} s  max |d crossing| {worst['crossing_rpm']:.1g} rpm"
              + ("" if not bad else "  DISAGREE: " + "; ".join(bad)))
        ok &= not bad
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline-ref", default="main")
    args = ap.parse_args()
    base = load_baseline(args.baseline_ref)
    failed = False
    print(f"{'tube':<12}{'bands':>6}{'baseline cpu s':>22}{'new cpu s':>20}{'ratio':>8}")
    for name, desc in (("EI_z/EI_y=0.95", default_description().with_tube(stiffness_factor_z=ANISO)),
                       ("isotropic", default_description())):
        smap = stability_map(desc, ZETAS, FACTORS, SPEEDS)
        n_bands = sum(len(c) for row in smap.unstable_bands_rpm for c in row)
        new.map_band_origins(desc, smap)  # warm both (first-call imports, caches of the solvers)
        base.map_band_origins(desc, smap)
        tb, tn = [], []
        for _ in range(args.repeat):
            ob, wb, cb = timed(base.map_band_origins, desc, smap)
            on, wn, cn = timed(new.map_band_origins, desc, smap)
            tb.append((cb, wb))
            tn.append((cn, wn))
        cb, wb = min(tb)
        cn, wn = min(tn)
        print(f"{name:<12}{n_bands:>6}{cb:>14.3f} ({wb:.3f}){cn:>12.3f} ({wn:.3f}){cb / cn:>8.1f}")
        bad, worst = compare(ob, on)
        print("   max |diff| new vs baseline: " + ", ".join(f"{k} {v:.2g}" for k, v in worst.items()))
        for line in bad:
            print("   DISAGREE:", line)
        failed |= bool(bad)
        print(f"   band_origin {ZETA_MUTATIONS} with the mutated models:")
        failed |= not compare_mutations(base, desc.with_damping_ratio(ZETA_MUTATIONS))
    print("reports agree within the stated tolerances" if not failed else "REPORTS DISAGREE")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
