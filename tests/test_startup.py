"""What a map worker process imports, and the pool warm-up of ``rotorstab map``.

Importing scipy costs ~0.25 s of every process start (measured, ``-X importtime``); the
Hill map's spawned workers need none of it, and ``executor.warm_up`` starts them with the
map already imported. These are the mechanisms the map's start-up relies on; their effect
on wall time is measured in ``benchmarks/bench_map.py``, not asserted here.
"""

from __future__ import annotations

import multiprocessing
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor

from comparisons.harness.executor import InlineExecutor, warm_up

WORKER_SWEEP = """
import sys
import numpy as np
from physical_description import default_description
from linear_models.stability_map import _hill_rows, DEFAULT_EDGE_TOL_RPM
d = default_description().with_tube(stiffness_factor_z=0.95)
_hill_rows(d, ((0.02, 1.0),), np.linspace(300.0, 2500.0, 12), None, True, DEFAULT_EDGE_TOL_RPM, None)
print(sorted({m.split('.')[0] for m in sys.modules if m.split('.')[0] in ('scipy', 'matplotlib', 'exudyn')}))
"""


def _imported(name: str) -> bool:
    return name in sys.modules


def test_a_hill_map_task_imports_no_scipy():
    out = subprocess.run([sys.executable, "-c", WORKER_SWEEP], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_warm_up_starts_the_workers_and_imports_the_modules():
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=spawn) as ex:  # one worker: its tasks run in order
        assert not ex.submit(_imported, "linear_models.stability_map").result()
        warm_up(ex, ("linear_models.stability_map",), 1)
        assert ex.submit(_imported, "linear_models.stability_map").result()
    with ProcessPoolExecutor(max_workers=2, mp_context=spawn) as ex:
        warm_up(ex, ("linear_models.stability_map",), 2)
        # CPython's pool keeps its processes in _processes; a change there fails here, visibly
        assert len(ex._processes) == 2, "both workers are started before any real task"
    warm_up(InlineExecutor(), ("linear_models.stability_map",), 2)  # nothing to start: a no-op
