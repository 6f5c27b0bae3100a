"""`make bench`: how render cost grows with layers, exact and optimised, and the other timings
issue 6 sets targets for. Prints one markdown table and writes it to bench/results.md.

Render times are medians of several runs, reported as ratios to the recipe cut to its base and
one layer (`--only 1`), measured side by side in one run: the machine is shared and noisy, so only
ratios mean anything. The exact scene (every layer its own cone, ~N^2 shadow work) is far too slow
at 512 px with area lights for 50-70 layers (hours), so it is timed at a small size; its picture is
compared with the optimised one at that size.

    python bench/run.py [--runs 3] [--size 512] [--exact-size 96] [--quick]
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from iriscompile import pipeline  # noqa: E402
from iriscompile.compare import compare  # noqa: E402
from iriscompile.model import Options, Selection  # noqa: E402

RECIPE = ROOT / "bench" / "blue-70.yaml"
LAYER_COUNTS = (1, 12, 30, 50, 70)


def selection(n: int) -> Selection:
    return Selection(only=tuple(range(1, n + 1)))


def render_time(opts: Options, out: str, runs: int) -> tuple:
    """(median wall seconds of povray alone, scene): the compile (and 2D compositing, cached after
    the first run) is done once, outside the timing."""
    recipe = pipeline.load(str(RECIPE))
    scene = pipeline.resolve(recipe, opts)
    text = pipeline.emit(scene)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        pipeline.render_scene(scene, text, out)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), scene


def composite_time(n: int, size: int) -> float:
    """Seconds to build the optimised scene's composites from nothing (a fresh cache)."""
    with tempfile.TemporaryDirectory() as cache:
        old = os.environ.get("IRISCOMPILE_CACHE")
        os.environ["IRISCOMPILE_CACHE"] = cache
        try:
            recipe = pipeline.load(str(RECIPE))
            t0 = time.perf_counter()
            pipeline.resolve(recipe, Options(width=size, height=size, selection=selection(n)))
            return time.perf_counter() - t0
        finally:
            if old is None:
                del os.environ["IRISCOMPILE_CACHE"]
            else:
                os.environ["IRISCOMPILE_CACHE"] = old


def command_time(args, runs=5, **env) -> float:
    """Median wall seconds of `iriscompile ARGS` as a user's shell runs it: Python's start and
    imports included, bytecode cached (PYTHONDONTWRITEBYTECODE, set in some sandboxes, would make
    every run recompile the package: ~0.05 s that no user pays). One untimed run first."""
    environ = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    environ.update(env)
    times = []
    for i in range(runs + 1):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "iriscompile", *args], cwd=ROOT, capture_output=True, text=True,
                           env=environ)
        if i == 0:
            continue
        times.append(time.perf_counter() - t0)
        if r.returncode != 0:
            raise SystemExit(f"iriscompile {' '.join(args)} failed:\n{r.stderr}")
    return statistics.median(times)


def povray_version() -> str:
    err = subprocess.run(["povray", "--version"], capture_output=True, text=True).stderr
    return next((ln.strip() for ln in err.splitlines() if ln.startswith("POV-Ray")), "POV-Ray")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--exact-size", type=int, default=96)
    ap.add_argument("--quick", action="store_true", help="fewer runs, smaller images, no catalog (a smoke test)")
    ap.add_argument("--no-catalog", action="store_true")
    a = ap.parse_args(argv)
    if a.quick:
        a.runs, a.size, a.exact_size, a.no_catalog = 1, 128, 64, True
    tmp = tempfile.mkdtemp(prefix="bench-")
    lines = [f"# Benchmark ({datetime.date.today().isoformat()})", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
             f"{povray_version()}.",
             f"Recipe: bench/blue-70.yaml cut with --only 1-N. Load average at start: "
             f"{os.getloadavg()[0]:.2f}.", ""]

    # -- render cost against layers --------------------------------------------------------------
    final = dict(width=a.size, height=a.size, quality="final")
    small = dict(width=a.exact_size, height=a.exact_size, quality="preview", antialias=0.3)
    rows = []
    for n in LAYER_COUNTS:
        print(f"layers {n}: optimised {a.size} px final ...", file=sys.stderr, flush=True)
        opt_t, opt_scene = render_time(Options(selection=selection(n), **final), f"{tmp}/opt-{n}.png", a.runs)
        print(f"layers {n}: preview 400 px ...", file=sys.stderr, flush=True)
        prev_t, _ = render_time(Options(selection=selection(n), width=400, height=400, quality="preview"),
                                f"{tmp}/prev-{n}.png", a.runs)
        print(f"layers {n}: exact and optimised at {a.exact_size} px ...", file=sys.stderr, flush=True)
        ex_t, _ = render_time(Options(selection=selection(n), exact=True, **small), f"{tmp}/ex-{n}.png", 1)
        so_t, _ = render_time(Options(selection=selection(n), **small), f"{tmp}/so-{n}.png", 1)
        diff = compare(f"{tmp}/so-{n}.png", f"{tmp}/ex-{n}.png")
        rows.append(dict(n=n, opt=opt_t, groups=len(opt_scene.composites), prev=prev_t, exact=ex_t, small_opt=so_t,
                         rms=diff.rms, fail=diff.fail_fraction, passed=diff.passed,
                         comp=composite_time(n, a.size)))
    one = rows[0]
    lines += ["## Render time against layers", "",
              f"Optimised: {a.size} px, final quality (5x5 adaptive area light, antialiasing 0.3, cornea), "
              f"median of {a.runs}. Exact and its optimised twin: {a.exact_size} px, point lights, antialiasing 0.3, "
              "one run. Difference: optimised against exact at that size (golden limits: rms 0.01, 0.5% of pixels "
              "past 0.1). Composite: building the optimised scene's 2D composites from an empty cache.", "",
              "| layers | optimised s | x 1 layer | groups | preview 400 px s | exact s | exact x 1 layer | "
              "optimised (small) s | exact / optimised | rms | pixels past 0.1 | golden limits | composite s |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']} | {r['opt']:.2f} | {r['opt'] / one['opt']:.2f} | {r['groups']} | {r['prev']:.2f} | "
                     f"{r['exact']:.2f} | {r['exact'] / one['exact']:.1f} | {r['small_opt']:.2f} | "
                     f"{r['exact'] / r['small_opt']:.1f} | {r['rms']:.4f} | {100 * r['fail']:.2f}% | "
                     f"{'pass' if r['passed'] else 'FAIL'} | {r['comp']:.2f} |")

    # -- the other targets ---------------------------------------------------------------------
    print("check / compile / flatten / textures ...", file=sys.stderr, flush=True)
    check_t = command_time(["check", str(RECIPE)])
    compile_t = command_time(["compile", str(RECIPE), "-o", f"{tmp}/c.pov"])
    from iriscompile import composite, kernel

    engine = "compiled kernel" if kernel.why_not() is None else f"numpy ({kernel.why_not()})"
    flatten_args = ["flatten", str(ROOT / "recipes" / "blue-50.yaml"), "-o", f"{tmp}/flat.png", "--size", "1024"]
    flatten_t = command_time(flatten_args)
    flatten_numpy_t = command_time(flatten_args, runs=3, IRISCOMPILE_ENGINE="numpy")
    recipe50 = pipeline.load(str(ROOT / "recipes" / "blue-50.yaml"))
    scene50 = pipeline.resolve(recipe50, Options(exact=True, cornea=False, lighting="flat", match_textures=False))
    layers50 = list(reversed(scene50.layers))
    core = {}
    for name in ("kernel", "numpy"):
        if name == "kernel" and kernel.load() is None:
            continue
        composite.composite_fast(scene50, layers50, 1024, with_base=True, with_top=True, engine=name)  # maps read
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            composite.composite_fast(scene50, layers50, 1024, with_base=True, with_top=True, engine=name)
            times.append(time.perf_counter() - t0)
        core[name] = statistics.median(times)
    with tempfile.TemporaryDirectory() as tex:
        textures_t = command_time(["textures", "--force", "--out", tex], runs=1)
    lines += ["", "## Other timings (wall, Python start included, median of 5 unless noted)", "",
              f"2D compositing here: {engine}.", "",
              "| what | seconds | target |", "|---|---|---|",
              f"| `check` of a 70-layer recipe | {check_t:.3f} | < 0.3 |",
              f"| `compile` of a 70-layer recipe (textures exist) | {compile_t:.3f} | < 0.5 |",
              f"| `flatten` of 50 layers at 1024 px, whole command (16-bit PNG written) | {flatten_t:.2f} | < 1 |",
              f"| the same with IRISCOMPILE_ENGINE=numpy, the fallback (median of 3) | {flatten_numpy_t:.2f} | |"]
    for name, t in core.items():
        lines.append(f"| `flatten` of 50 layers at 1024 px, compositing alone, {name} (median of 3) | {t:.3f} | |")
    lines += [f"| the whole texture library (`textures --force`, one run) | {textures_t:.2f} | < 10 |",
              f"| preview of 50 layers at 400 px (render alone) | {rows[3]['prev']:.2f} | < 3 |"]

    if not a.no_catalog:
        print("catalog ...", file=sys.stderr, flush=True)
        sys.path.insert(0, str(ROOT / "bench"))
        import catalog_bench

        lines += ["", "## Catalog throughput", ""]
        catalog_bench.run(lines)
        print("catalogs on Dask ...", file=sys.stderr, flush=True)
        import cluster_bench

        lines.append("")
        cluster_bench.run(lines)

    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "bench" / "results.md"
    tmp_out = out.with_suffix(".md.tmp")
    tmp_out.write_text(text)
    os.replace(tmp_out, out)
    print(f"wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
