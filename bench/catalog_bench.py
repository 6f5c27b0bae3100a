"""Catalog throughput: items per minute of `catalog build` at preview and final quality, with the
near-infrared render and the ground truth (sidecar, mask, label and highlight renders), and what
each of an item's commands costs.

    python bench/catalog_bench.py [--size 192] [--seeds 2] [--jobs N ...] [--no-nir] [--quality Q]
                                  [--dataset N [--dataset-only]] [--split N]

An item is everything the build makes for it: the RGB render, the NIR render, the label render,
mask and sidecar; a build is its items, then annotations.json and the index (thumbnails, sheet.png,
index.html), as `catalog build` writes them, so its time and CPU-seconds are the whole build's. The catalog is the three bundled paper recipes x N seeds, built from scratch in a
temporary folder, with an empty cache (`--warm`: the cache as it is), so each item's seeded
textures are generated as in a new catalog. Every povray run is counted and its own statistics
kept (POVRAY_WRAPPER, through IRISCOMPILE_POVRAY: a shell script that copies povray's messages to a
file per run, a few ms each), which gives povray start-ups per item and the part of the work
that is povray tracing rays (its "Trace Time"); CPU-seconds per item are those of the build's
processes and of the build itself (getrusage of the waited-for children and of this process). Then one item of each recipe is built again
alone (the build's own process, jobprocess.py), timed: its wall time, start-ups and the share of
that wall time povray spent tracing.
`run(report)` is for bench/run.py: it appends markdown lines to `report` (a list) and returns the
rows; `main()` prints the table.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from iriscompile.catalog.runner import BATCH, JOBS_PER_CORE

# povray's messages copied to a file per run ($$: the wrapper's pid, unique while it runs)
POVRAY_WRAPPER = """#!/bin/bash
exec 2> >(tee "$IRISCOMPILE_BENCH_POVLOG/$$-$RANDOM.log" >&2)
exec povray "$@"
"""


RECIPES = ("brown-12", "green-30", "blue-50")


def _restore(saved: Dict[str, Optional[str]]) -> None:
    """Put the environment variables back as they were (None: it was not set)."""
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _catalog(folder: Path, seeds: int) -> Path:
    p = folder / "bench.yaml"
    p.write_text(
        "catalog: 1\nname: bench\n"
        f"recipes: [{', '.join(f'{ROOT}/recipes/{r}.yaml' for r in RECIPES)}]\n"
        f"axes: {{seed: [{', '.join(str(100 + k) for k in range(seeds))}]}}\n")
    return p


def _povray_logs(folder: Path) -> List[str]:
    return [p.read_text(errors="replace") for p in sorted(folder.glob("*.log"))]


def _trace(logs: Sequence[str]):
    """povray's own Trace Time over the logs: (wall seconds, CPU-seconds)."""
    from iriscompile.compiler.povray import trace_seconds

    walls, cpus = zip(*(trace_seconds(t) for t in logs)) if logs else ((0.0,), (0.0,))
    return sum(walls), sum(cpus)


def _alone(jobs, folder: str, seeds: int, logdir: Path) -> List[Dict]:
    """The first item of each recipe (items go recipe by recipe, `seeds` each) built again alone,
    as the build builds it (its own process, outputs overwritten): wall seconds, povray start-ups,
    the seconds povray traced rays, CPU-seconds."""
    import json
    import resource

    rows = []
    for recipe, job in zip(RECIPES, list(jobs)[::seeds]):
        for p in logdir.glob("*.log"):
            p.unlink()
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        spec = json.dumps({"name": job.name, "nir": job.with_nir, "threads": job.threads})
        r = subprocess.run([sys.executable, "-m", "iriscompile.jobprocess", spec], cwd=folder,
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode != 0:
            raise RuntimeError(f"{job.name}: {r.stderr.strip()[-500:]}")
        logs = _povray_logs(logdir)
        trace_wall, _ = _trace(logs)
        rows.append({"item": job.name, "recipe": recipe, "wall": wall, "startups": len(logs),
                     "trace": trace_wall, "cpu": after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime})
    return rows


def measure(quality: str, size: int = 192, seeds: int = 2, jobs: int = 2, nir: bool = True,
            time_steps: bool = True, cold: bool = True, dataset: int = 0) -> Dict:
    """One build from scratch. `cold`: with an empty cache (the texture library kept), so every
    seeded texture and composite is made afresh, as in a new catalog's build. `dataset`: instead of
    the three recipes x `seeds`, the first `dataset` items of recipes/catalogs/dataset-1000.yaml
    (every axis drawn at random: views, layers, pupils, lighting)."""
    import resource
    from iriscompile.catalog.annotations import write_annotations
    from iriscompile.catalog.catalogdir import expand
    from iriscompile.catalog.gallery import write_index
    from iriscompile.catalog.runner import ensure_library, run_jobs
    from iriscompile.files.places import library_dir

    ensure_library()
    keys = ("IRISCOMPILE_CACHE", "IRISCOMPILE_TEXTURES", "IRISCOMPILE_POVRAY", "IRISCOMPILE_BENCH_POVLOG", "PYTHONPATH")
    saved = {k: os.environ.get(k) for k in keys}
    # the items' processes run this checkout's code, not whichever the venv's install points at
    os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([saved["PYTHONPATH"]] if saved["PYTHONPATH"] else []))
    with tempfile.TemporaryDirectory(prefix="catalog-bench-") as tmp:
        if cold:       # the builds' commands inherit this environment
            os.environ["IRISCOMPILE_TEXTURES"] = str(library_dir())
            os.environ["IRISCOMPILE_CACHE"] = os.path.join(tmp, "cache")
        logdir = Path(tmp, "povray-logs")
        logdir.mkdir()
        wrapper = Path(tmp, "povray")
        wrapper.write_text(POVRAY_WRAPPER)
        wrapper.chmod(0o755)
        os.environ["IRISCOMPILE_POVRAY"] = str(wrapper)
        os.environ["IRISCOMPILE_BENCH_POVLOG"] = str(logdir)
        try:
            c = _dataset(Path(tmp), dataset) if dataset else _catalog(Path(tmp), seeds)
            t0 = time.monotonic()
            out = os.path.join(tmp, "out")
            ex = expand(str(c), out, width=size, height=size, quality=quality, nir=nir)
            t_expand = time.monotonic() - t0
            before = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
            res = run_jobs(ex.jobs, out, workers=jobs)
            after = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
            if res.failed:
                raise RuntimeError("; ".join(res.failed))
            # what `catalog build` does after its items (commands/catalog.py _report): part of the build
            t_index = time.monotonic()
            write_annotations(out)
            write_index(out)
            t_index = time.monotonic() - t_index
            indexed = resource.getrusage(resource.RUSAGE_SELF)
            logs = _povray_logs(logdir)
            steps = _alone(ex.jobs, out, seeds, logdir) if time_steps and not dataset else []
        finally:
            _restore(saved)
    n = len(ex.jobs)
    # the items' processes and povray's, and the build's own (it prepares what the items share)
    cpu = sum(a.ru_utime - b.ru_utime + a.ru_stime - b.ru_stime for a, b in zip(after, before))
    index_cpu = indexed.ru_utime - after[1].ru_utime + indexed.ru_stime - after[1].ru_stime
    trace_wall, trace_cpu = _trace(logs)
    seconds = res.seconds + t_index
    return {"quality": quality, "size": size, "items": n, "jobs": jobs, "nir": nir, "seconds": round(seconds, 1),
            "items_per_minute": round(60 * n / seconds, 2), "expand_s": round(t_expand, 3), "steps": steps,
            "cold": cold, "cpu_per_item": (cpu + index_cpu) / n, "startups_per_item": len(logs) / n,
            "index_cpu_per_item": index_cpu / n, "index_s": round(t_index, 1),
            "trace_cpu_per_item": trace_cpu / n, "trace_wall_per_item": trace_wall / n,
            "trace_share": trace_cpu / (seconds * _cores()), "dataset": dataset}


DATASET = ROOT / "recipes" / "catalogs" / "dataset-1000.yaml"
DATASET_TARGET = (10_000, 60.0)        # issue 26: 10,000 preview items (256 px, NIR, truth) in <= 60 min


def _dataset(folder: Path, count: int) -> Path:
    """recipes/catalogs/dataset-1000.yaml drawn to `count` items, its recipes named absolutely."""
    import re

    text = DATASET.read_text()
    text = re.sub(r"(?m)^count: \d+$", f"count: {count}", text)
    text = text.replace("recipes: [../", f"recipes: [{DATASET.parent.parent}/").replace(
        ", ../", f", {DATASET.parent.parent}/")
    p = folder / "dataset.yaml"
    p.write_text(text)
    return p


def measure_dataset(count: int, jobs: Optional[int] = None) -> Dict:
    """A timed build of `count` items of the data set (256 px preview, NIR and truth, an empty
    cache, the build's default jobs), and the time 10,000 such items would take at that rate."""
    from iriscompile.catalog.runner import default_jobs

    r = measure("preview", 256, jobs=jobs or default_jobs(), time_steps=False, dataset=count)
    r["extrapolated_minutes"] = DATASET_TARGET[0] * r["seconds"] / r["items"] / 60
    return r


def dataset_lines(r: Dict) -> List[str]:
    n, limit = DATASET_TARGET
    return [f"The first {r['items']} items of recipes/catalogs/dataset-1000.yaml (every axis drawn at random; "
            f"256 px preview, NIR and truth; an empty cache; {r['jobs']} jobs) built in {r['seconds']} s, "
            f"annotations.json and the index included ({r['index_s']} s of it): "
            f"{r['items_per_minute']} items/minute, {r['cpu_per_item']:.2f} CPU-s per item "
            f"({r['index_cpu_per_item']:.3f} of it the index and annotations), "
            f"{r['startups_per_item']:.2f} povray start-ups per item, povray tracing "
            f"{100 * r['trace_share']:.0f} % of the cores' time. At that rate {n:,} items take "
            f"{r['extrapolated_minutes']:.0f} min (extrapolated from {r['items']} items; target <= {limit:g} min: "
            f"{'met' if r['extrapolated_minutes'] <= limit else 'not met'})."]


def split(count: int = 12, batch: int = BATCH) -> Dict:
    """Where a data-set item's CPU goes (bench/item_split.py): the first `count` items of
    recipes/catalogs/dataset-1000.yaml (256 px preview, NIR and truth, an empty cache, what the
    build prepares first made first), built in batches of `batch` in one process, as a local
    build's kept job process builds them. Returns item_split's JSON."""
    import json
    from iriscompile.catalog.catalogdir import expand
    from iriscompile.catalog.runner import ensure_library, prepare_shared
    from iriscompile.files.places import library_dir

    ensure_library()
    with tempfile.TemporaryDirectory(prefix="catalog-bench-") as tmp:
        env = dict(os.environ, IRISCOMPILE_TEXTURES=str(library_dir()), IRISCOMPILE_CACHE=os.path.join(tmp, "cache"),
                   PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
        out = os.path.join(tmp, "out")
        saved = {k: os.environ.get(k) for k in env}
        os.environ.update(env)
        try:
            ex = expand(str(_dataset(Path(tmp), count)), out, width=256, height=256, quality="preview", nir=True)
            prepare_shared(ex.jobs[0], out)         # as the build does, before its items
        finally:
            _restore(saved)
        r = subprocess.run([sys.executable, str(ROOT / "bench" / "item_split.py"), out, str(batch)]
                           + [j.name for j in ex.jobs], env=env, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"bench/item_split.py: {r.stderr.strip()[-1500:]}")
        return json.loads(r.stdout)


def split_lines(d: Dict) -> List[str]:
    """The split as a table: CPU-s per item in the first batch (a new process: its start and
    imports too) and in the later ones (the kept process), Python by stage, povray by phase."""
    first, later = d["batches"][0], d["batches"][1:]
    n1, n2 = first["items"], sum(b["items"] for b in later) or 1

    def per(key, which):
        return sum(b[which][key] for b in later) / n2 if later else float("nan")

    py1, py2 = (first["python"] + d["start"]) / n1, sum(b["python"] for b in later) / n2 if later else float("nan")
    pov = lambda b: b["povray"]["total (getrusage)"]  # noqa: E731
    pv1, pv2 = pov(first) / n1, sum(pov(b) for b in later) / n2 if later else float("nan")
    lines = [f"CPU-seconds per item (bench/item_split.py: the first {n1 + (n2 if later else 0)} items of "
             "dataset-1000.yaml, 256 px preview, NIR and truth, an empty cache, in batches of "
             f"{n1}, one after another in one process as a local build's kept job process builds them; "
             "Python's stages by time.process_time, povray's phases by its own statistics, its whole by "
             "getrusage of the children):", "",
             "| part | first batch (a new process) | later batches (the kept process) |", "|---|---|---|",
             f"| **all** | **{py1 + pv1:.3f}** | **{py2 + pv2:.3f}** |",
             f"| Python | {py1:.3f} | {py2:.3f} |",
             f"| Python: start and imports | {d['start'] / n1:.3f} | - |"]
    stages = sorted(first["stages"], key=lambda k: -(per(k, "stages") if later else first["stages"][k]))
    for k in stages:
        lines.append(f"| Python: {k} | {first['stages'][k] / n1:.3f} | {per(k, 'stages'):.3f} |")
    lines.append(f"| povray | {pv1:.3f} | {pv2:.3f} |")
    for k in ("parse", "bounding", "photon", "radiosity", "trace"):
        lines.append(f"| povray: {k} | {first['povray'][k] / n1:.3f} | {per(k, 'povray'):.3f} |")
    rest = lambda b: pov(b) - sum(b["povray"][k] for k in ("parse", "bounding", "photon", "radiosity", "trace"))  # noqa: E731
    lines.append(f"| povray: the rest (start-up, the maps read, the frames written) | {rest(first) / n1:.3f} | "
                 f"{sum(rest(b) for b in later) / n2 if later else float('nan'):.3f} |")
    frames = [f for b in d["batches"] for f in b["frames"]]
    passes = ("image", "NIR", "label", "highlight")
    if frames and len(frames) % len(passes) == 0:
        k = len(frames) // len(passes)
        lines += ["", "povray's trace CPU-s per pass, mean over the items: " + ", ".join(
            f"{name} {sum(f[1] for f in frames[i::len(passes)]) / k:.3f}" for i, name in enumerate(passes))
            + " (each item's frames in this order)."]
    return lines


def measure_expand(count: int = 1000) -> float:
    from iriscompile.catalog.catalogdir import expand

    with tempfile.TemporaryDirectory(prefix="catalog-bench-") as tmp:
        t0 = time.monotonic()
        expand(str(ROOT / "recipes" / "catalogs" / "dataset-1000.yaml"), tmp)
        return time.monotonic() - t0


def povray_idle(runs: int = 3) -> Dict:
    """What one povray run costs whatever the scene: a 16 px sphere, wall and CPU seconds (median)."""
    import resource

    walls, cpus = [], []
    with tempfile.TemporaryDirectory(prefix="catalog-bench-") as tmp:
        Path(tmp, "t.pov").write_text("camera { location -5*z look_at 0 }\n"
                                      "light_source { <0, 0, -10> rgb 1 }\nsphere { 0, 1 pigment { rgb 1 } }\n")
        for _ in range(runs):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run(["povray", "+It.pov", "+W16", "+H16", "-D", "-GA", "+WT1", "+Ot.png"], cwd=tmp,
                           check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return {"wall": sorted(walls)[runs // 2], "cpu": sorted(cpus)[runs // 2]}


def table(rows: List[Dict], expand_1000: Optional[float], idle: Optional[Dict] = None) -> List[str]:
    cache = "an empty cache" if all(r.get("cold") for r in rows) else "the cache as it was"
    lines = [f"Each build from scratch, with {cache}:", "",
             "| quality | size | NIR | items | parallel jobs | build time (s) | items/minute | against jobs = cores "
             "| CPU-s per item | of it povray tracing | povray tracing, share of the cores' time | povray start-ups per item |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    base = {r["quality"]: r["items_per_minute"] for r in rows if r["jobs"] == _cores()}
    for r in rows:
        b = base.get(r["quality"])
        against = f"{r['items_per_minute'] / b:.2f}x" if b else "-"
        lines.append(f"| {r['quality']} | {r['size']}² | {'yes' if r['nir'] else 'no'} | {r['items']} | {r['jobs']} | "
                     f"{r['seconds']} | {r['items_per_minute']} | {against} | {r['cpu_per_item']:.2f} | "
                     f"{r['trace_cpu_per_item']:.2f} s ({100 * r['trace_cpu_per_item'] / r['cpu_per_item']:.0f} %) | "
                     f"{100 * r['trace_share']:.0f} % | {r['startups_per_item']:.2f} |")
    if idle is not None:
        lines += ["", f"One povray run of a 16 px sphere (`povray +W16 +H16 -D +WT1`, median of 3): {idle['wall']:.2f} s wall, "
                      f"{idle['cpu']:.2f} s CPU, whatever the scene: POV-Ray's frontend waits in 50 ms steps. The passes "
                      f"(image, NIR, label, highlight) of a batch of up to {BATCH} items are the frames of as few "
                      f"povray runs as their options allow (catalog.item.build_items, pipeline.render_passes): one "
                      f"at preview; two at final, where the image and NIR are antialiased and the label passes "
                      f"must not be. `catalog build` runs {JOBS_PER_CORE} jobs (batches) per core by default "
                      f"(iriscompile/catalog/runner.py)."]
    lines += ["", "One item built again alone, as the build builds it (jobprocess.py, `--threads 1`, the cache warm; "
              "wall seconds, Python's start included); tracing is povray's own Trace Time:", "",
              "| quality | item | wall (s) | povray start-ups | povray tracing (s) | share of the wall time | CPU-s |",
              "|---|---|---|---|---|---|---|"]
    for r in rows:
        for s in r["steps"]:
            lines.append(f"| {r['quality']} | {s['item']} ({s['recipe']}) | {s['wall']:.2f} | {s['startups']} | "
                         f"{s['trace']:.2f} | {100 * s['trace'] / s['wall']:.0f} % | {s['cpu']:.2f} |")
    if expand_1000 is not None:
        lines.append("")
        lines.append(f"Expanding recipes/catalogs/dataset-1000.yaml (1,000 items): {expand_1000:.2f} s.")
    return lines


def _cores() -> int:
    from iriscompile.catalog.runner import usable_cores
    return usable_cores()


def job_counts(jobs: Optional[Sequence[int]] = None) -> List[int]:
    from iriscompile.catalog.runner import default_jobs
    return list(jobs) if jobs else sorted({_cores(), default_jobs()})


def run(report: Optional[list] = None, qualities=("preview", "final"), size: int = 192, seeds: int = 2,
        jobs: Optional[Sequence[int]] = None, nir: bool = True, cold: bool = True,
        dataset: int = 0) -> List[Dict]:
    """The table; with `dataset` > 0, also a timed build of that many data-set items and the
    10,000-item extrapolation."""
    rows = []
    for q in qualities:
        for j in job_counts(jobs):
            first = not rows or rows[-1]["quality"] != q       # the same commands: timed once per quality
            rows.append(measure(q, size, seeds, j, nir, time_steps=first, cold=cold))
    lines = ["### Catalog build (bench/catalog_bench.py)", ""] + table(rows, measure_expand(), povray_idle())
    lines += ["", "#### Where a data-set item's CPU goes", ""] + split_lines(split())
    if dataset:
        d = measure_dataset(dataset)
        rows.append(d)
        lines += ["", "#### A 10,000-item data set, extrapolated", ""] + dataset_lines(d)
    if report is not None:
        report.extend(lines)
    return rows


def main(argv=None) -> List[Dict]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=192)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--jobs", type=int, action="append",
                    help="parallel jobs (repeatable; default: one per core, then the build's default)")
    ap.add_argument("--no-nir", action="store_true")
    ap.add_argument("--warm", action="store_true", help="use the cache as it is (seeded textures may exist)")
    ap.add_argument("--quality", action="append", choices=("draft", "preview", "final"))
    ap.add_argument("--dataset", type=int, default=0, metavar="N",
                    help="also build N items of recipes/catalogs/dataset-1000.yaml (256 px) and extrapolate 10,000")
    ap.add_argument("--dataset-only", action="store_true", help="only that build (with --dataset N)")
    ap.add_argument("--split", type=int, default=0, metavar="N",
                    help="only where the CPU of N data-set items goes (bench/item_split.py)")
    a = ap.parse_args(argv)
    report: List[str] = []
    if a.split:
        print("\n".join(split_lines(split(a.split))))
        return []
    if a.dataset_only:
        d = measure_dataset(a.dataset or 500)
        print("\n".join(dataset_lines(d)))
        return [d]
    rows = run(report, tuple(a.quality or ("preview", "final")), a.size, a.seeds, a.jobs, not a.no_nir, not a.warm,
               a.dataset)
    print("\n".join(report))
    return rows


if __name__ == "__main__":
    main()
