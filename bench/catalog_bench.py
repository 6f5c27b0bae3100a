"""Catalog throughput: items per minute of `catalog build` at preview and final quality.

    python bench/catalog_bench.py [--size 192] [--seeds 2] [--jobs 2]

An item is everything the build makes for it: the RGB render, the label render, mask and sidecar.
The catalog is the three bundled paper recipes x N seeds, built from scratch in a temporary folder.
`run(report)` is for bench/run.py: it appends markdown lines to `report` (a list) and returns the
rows; `main()` prints the table.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _catalog(folder: Path, seeds: int) -> Path:
    p = folder / "bench.yaml"
    p.write_text(
        "catalog: 1\nname: bench\n"
        f"recipes: [{ROOT}/recipes/brown-12.yaml, {ROOT}/recipes/green-30.yaml, {ROOT}/recipes/blue-50.yaml]\n"
        f"axes: {{seed: [{', '.join(str(100 + k) for k in range(seeds))}]}}\n")
    return p


def measure(quality: str, size: int = 192, seeds: int = 2, jobs: int = 2) -> Dict:
    from iriscompile.catalog import ensure_library, expand, run_jobs

    ensure_library()
    with tempfile.TemporaryDirectory(prefix="catalog-bench-") as tmp:
        c = _catalog(Path(tmp), seeds)
        t0 = time.monotonic()
        ex = expand(str(c), os.path.join(tmp, "out"), width=size, height=size, quality=quality)
        t_expand = time.monotonic() - t0
        res = run_jobs(ex.jobs, os.path.join(tmp, "out"), workers=jobs)
        if res.failed:
            raise RuntimeError("; ".join(res.failed))
    n = len(ex.jobs)
    return {"quality": quality, "size": size, "items": n, "jobs": jobs, "seconds": round(res.seconds, 1),
            "items_per_minute": round(60 * n / res.seconds, 2), "expand_s": round(t_expand, 3)}


def measure_expand(count: int = 1000) -> float:
    from iriscompile.catalog import expand

    with tempfile.TemporaryDirectory(prefix="catalog-bench-") as tmp:
        t0 = time.monotonic()
        expand(str(ROOT / "recipes" / "catalogs" / "dataset-1000.yaml"), tmp)
        return time.monotonic() - t0


def table(rows: List[Dict], expand_1000: Optional[float]) -> List[str]:
    lines = ["| quality | size | items | parallel jobs | build time (s) | items/minute |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['quality']} | {r['size']}² | {r['items']} | {r['jobs']} | {r['seconds']} | "
                     f"{r['items_per_minute']} |")
    if expand_1000 is not None:
        lines.append("")
        lines.append(f"Expanding recipes/catalogs/dataset-1000.yaml (1,000 items): {expand_1000:.2f} s.")
    return lines


def run(report: Optional[list] = None, qualities=("preview", "final"), size: int = 192, seeds: int = 2,
        jobs: int = 2) -> List[Dict]:
    rows = [measure(q, size, seeds, jobs) for q in qualities]
    lines = ["### Catalog build (bench/catalog_bench.py)", ""] + table(rows, measure_expand())
    if report is not None:
        report.extend(lines)
    return rows


def main(argv=None) -> List[Dict]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=192)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--quality", action="append", choices=("draft", "preview", "final"))
    a = ap.parse_args(argv)
    report: List[str] = []
    rows = run(report, tuple(a.quality or ("preview", "final")), a.size, a.seeds, a.jobs)
    print("\n".join(report))
    return rows


if __name__ == "__main__":
    main()
