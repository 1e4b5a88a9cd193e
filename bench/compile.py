"""Print in-process compile times: the cocktail party and a 2,000 + 500 process synthetic model.

Targets (issue 2): party under 0.5 s, synthetic under 5 s, per encoding.
The unified-planning import (~1 s) is paid once, before timing.
Usage: python bench/compile.py [--repeat N] [--encodings htn,flat,classical]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from synthetic import synthetic_model  # noqa: E402

from compiler.pipeline import compile_files  # noqa: E402


def time_compile(paths: list[Path], encoding: str, repeat: int) -> tuple[float, float, dict]:
    """Median load and compile seconds over `repeat` runs, plus the last stats."""
    loads, compiles, stats = [], [], {}
    for _ in range(repeat):
        result = compile_files(paths, encoding=encoding)
        loads.append(result.timings["load"])
        compiles.append(result.timings["compile"])
        stats = result.compiled.stats
    return statistics.median(loads), statistics.median(compiles), stats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--encodings", default="htn,flat,classical")
    args = parser.parse_args()
    import unified_planning.shortcuts  # noqa: F401  - pay the import before timing

    with tempfile.TemporaryDirectory() as tmp:
        synthetic = Path(tmp) / "synthetic.ttl"
        synthetic.write_text(synthetic_model(2000, 500), encoding="utf-8")
        cases = [("cocktail party", [ROOT / "domains" / "cocktail_party"], 0.5),
                 ("synthetic 2000+500", [synthetic], 5.0)]
        print(f"{'model':<20} {'encoding':<10} {'load s':>8} {'compile s':>10} {'total s':>8} "
              f"{'target s':>8}  generated")
        for name, paths, target in cases:
            for enc in args.encodings.split(","):
                repeat = args.repeat if name == "cocktail party" else 1
                try:
                    load_s, comp_s, stats = time_compile(paths, enc, repeat)
                except Exception as err:  # noqa: BLE001 - a benchmark reports, it does not stop
                    print(f"{name:<20} {enc:<10} failed: {type(err).__name__}: {err}")
                    continue
                total = load_s + comp_s
                flag = "ok" if total <= target else "SLOW"
                gen = ", ".join(f"{v} {k}" for k, v in stats.items() if isinstance(v, int))
                print(f"{name:<20} {enc:<10} {load_s:8.3f} {comp_s:10.3f} {total:8.3f} {target:8.1f}  "
                      f"{gen} [{flag}]")


if __name__ == "__main__":
    main()
