"""Regenerate docs/figures/ramp_rates.png: 1x cut of run-ups and run-downs through the band at falling rates.

Run:  PYTHONPATH=. python docs/figures/ramp_rates.py [--data ramp_rates.json]   (~3 min of simulation)
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from comparisons.report.figures.rig_plots import plot_ramp_rates
from comparisons.testlab import order_analysis
from linear_models.campbell import critical_speeds
from linear_models.ramp import band_amplification, linear_ramp
from mbs_models.experiments import simulate_ramp
from physical_description import default_description

HERE = Path(__file__).resolve().parent
RAMPS = ((1200, 1400, 5), (1250, 1350, 10), (1250, 1350, 20), (1250, 1350, 40),
         (1400, 1200, 5), (1350, 1250, 10), (1350, 1250, 20), (1350, 1250, 40))


def compute() -> list[dict]:
    d = default_description()
    out = []
    for frm, to, dur in RAMPS:
        r = simulate_ramp(d, frm, to, dur)
        oa = order_analysis(r.displacement_m, r.tacho_rad, r.sample_rate_hz, sensors=list(r.sensors),
                            window_s=1.0, overlap=0.9)
        out.append({"from": frm, "to": to, "dur": dur, "speeds": oa.speeds_rpm.tolist(),
                    "cut": oa.order_cuts[0, 0, 0].tolist()})
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=None, help="reuse runs stored by --save instead of simulating")
    ap.add_argument("--save", default=None, help="store the computed runs (JSON) here")
    args = ap.parse_args()
    runs = json.loads(Path(args.data).read_text()) if args.data else compute()
    if args.save:
        Path(args.save).write_text(json.dumps(runs))
    d = default_description()
    band = band_amplification(d, *linear_ramp(1250.0, 1350.0, 10.0)).bands[0].band_rpm
    fig = plot_ramp_rates([{"label": f"{'up' if r['to'] > r['from'] else 'down'} "
                                     f"{abs(r['to'] - r['from']) / r['dur']:g} rpm/s",
                            "speeds_rpm": r["speeds"], "amplitude_m": r["cut"]} for r in runs],
                          bands_rpm=[band], critical_rpm=critical_speeds(d, 1, n_modes=1).first("forward", 0))
    fig.savefig(HERE / "ramp_rates.png", dpi=80)


if __name__ == "__main__":
    main()
