"""Regenerate docs/figures/example_<name>_map.png and _campbell.png for the README's examples.

Run:  python docs/figures/examples.py   (~1 min: one map and one Campbell diagram per example)

Each figure is drawn by the command a user runs, from the JSON it stores: ``rotorstab init
--example NAME``, then ``rotorstab map --config FILE --out DIR`` and ``rotorstab campbell
--config FILE --out DIR`` (their ``map.json`` / ``campbell.json`` and ``figures/``).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
EXAMPLES = ("mast", "stepped")


def rotorstab(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "comparisons", *args, "-q"], check=True)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name in EXAMPLES:
            cfg = Path(tmp) / f"{name}.toml"
            out = Path(tmp) / name
            rotorstab("init", str(cfg), "--example", name)
            rotorstab("map", "--config", str(cfg), "--out", str(out))
            rotorstab("campbell", "--config", str(cfg), "--out", str(out))
            shutil.copyfile(out / "figures" / "stability_map.png", HERE / f"example_{name}_map.png")
            shutil.copyfile(out / "figures" / "campbell.png", HERE / f"example_{name}_campbell.png")
            print(f"{name}: {HERE / f'example_{name}_map.png'}, {HERE / f'example_{name}_campbell.png'}")


if __name__ == "__main__":
    main()
