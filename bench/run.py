"""`make bench`: what final renders cost against their first layer, where that time goes, the oblique
view against the front view at every quality, how the exact and optimised scenes grow with layers,
the other timings issue 6 sets targets for, and catalog throughput. Prints one markdown report
and writes it to bench/results.md.

The machine is shared and noisy, so renders that are compared are timed side by side: every run
renders each cut of a recipe once, in turn (alternating), and the report gives medians and ratios.
POV-Ray's own statistics (pixels, antialiasing samples, rays, shadow-ray tests, CPU-seconds) come
with every render; they do not depend on the load and say where the time goes.

    python bench/run.py [--runs 2] [--size 512] [--recipe NAME ...] [--no-views] [--no-layers] [--no-meniscus] [--no-catalog] [--quick]
                        [--dataset-items 500]
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Dict, List, Optional

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from iriscompile import pipeline
from iriscompile.compiler.compare import compare
from iriscompile.model import LidsSpec, Options, Selection

LAYERS_RECIPE = ROOT / "bench" / "blue-70.yaml"
LAYER_COUNTS = (1, 12, 30, 50, 70)
TARGET_RATIO = 2.0


def recipes() -> List[Path]:
    """Every bundled recipe, and the 70-layer bench recipe."""
    return sorted((ROOT / "recipes").glob("*.yaml")) + [LAYERS_RECIPE]


def selection(n: int) -> Selection:
    return Selection(only=tuple(range(1, n + 1)))


# -- povray's statistics ---------------------------------------------------------------------------

_STATS = {
    "pixels": r"Pixels:\s+(\d+)",
    "samples": r"Samples:\s+(\d+)",
    "rays": r"Rays:\s+(\d+)",
    "shadow": r"Shadow Ray Tests:\s+(\d+)",
    "reflected": r"Reflected Rays:\s+(\d+)",
    "refracted": r"Refracted Rays:\s+(\d+)",
    "transmitted": r"Transmitted Rays:\s+(\d+)",
    "trace_s": r"Trace Time:.*?\(\s*([\d.]+) seconds\)",
    "cpu_s": r"Trace Time:.*?\n.*?with\s+([\d.]+)\s+CPU-seconds",
}


def povray_stats(log: str) -> Dict[str, float]:
    """The render statistics povray prints at the end of every render (iriscompile keeps its log)."""
    out = {}
    for key, pattern in _STATS.items():
        m = re.search(pattern, log)
        out[key] = float(m.group(1)) if m else 0.0
    return out


class Case:
    """One render to time: a recipe under some options, compiled once (2D composites cached).
    `loaded`: the recipe as loaded and changed (the file's otherwise); `drop`: leave out the SDL
    lines that call this macro (the scene without one object, to time what it costs)."""

    def __init__(self, label: str, recipe: Path, opts: Options, out: str, loaded=None, drop: str = ""):
        self.label, self.recipe, self.opts, self.out = label, recipe, opts, out
        self.scene = pipeline.resolve(loaded if loaded is not None else pipeline.load(str(recipe)), opts)
        self.text = pipeline.emit(self.scene)
        if drop:
            self.text = "".join(line for line in self.text.splitlines(True) if f"{drop}(" not in line)
        self.walls: List[float] = []
        self.stats: List[Dict[str, float]] = []

    def render(self) -> None:
        t0 = time.perf_counter()
        log = pipeline.render_scene(self.scene, self.text, self.out)
        self.walls.append(time.perf_counter() - t0)
        self.stats.append(povray_stats(log))

    @property
    def wall(self) -> float:
        return statistics.median(self.walls)

    @property
    def cpu(self) -> float:
        return statistics.median(s["cpu_s"] for s in self.stats)

    def stat(self, key: str) -> float:
        return self.stats[0][key]      # the same in every run: renders are deterministic

    @property
    def groups(self) -> int:
        return len(self.scene.composites)


def alternate(cases: List[Case], runs: int, say=None) -> None:
    """`runs` rounds, each rendering every case once; the order turns by one each round, so no case
    always runs first (or always right after the heaviest one)."""
    for r in range(runs):
        k = r % len(cases)
        for c in cases[k:] + cases[:k]:
            if say:
                say(f"  {c.recipe.stem} {c.label} (run {r + 1}/{runs})")
            c.render()


# -- final renders against their first layer ---------------------------------------------------------

def recipe_cases(recipe: Path, size: int, tmp: str, solos: int) -> List[Case]:
    """floor (no paint layers), the first-layer cut, `solos` single layers spread over the stack,
    and every layer."""
    final = dict(width=size, height=size, quality="final")
    stem = recipe.stem
    numbers = [layer.number for layer in pipeline.load(str(recipe)).layers if layer.enabled]
    n = len(numbers)
    picks = sorted({numbers[min(len(numbers) - 1, round((i + 1) * (n - 1) / solos))] for i in range(solos)} - {1})
    cases = [Case("floor", recipe, Options(selection=Selection(only=()), **final), f"{tmp}/{stem}-floor.png"),
             Case("--only 1", recipe, Options(selection=Selection(only=(1,)), **final), f"{tmp}/{stem}-1.png")]
    cases += [Case(f"--solo {k}", recipe, Options(selection=Selection(solo=k), **final), f"{tmp}/{stem}-s{k}.png")
              for k in picks]
    cases.append(Case("all layers", recipe, Options(**final), f"{tmp}/{stem}-all.png"))
    return cases


def final_section(size: int, runs: int, solos: int, names: Optional[List[str]], tmp: str, say) -> List[str]:
    table = ["| recipe | layers | groups | floor s | `--only 1` s | all layers s | all / `--only 1` (wall) | "
             "all / `--only 1` (CPU) | `--solo k` / `--only 1` (k) | target |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    where = ["| recipe | cut | povray CPU s | pixels | AA samples | samples per pixel | rays | rays per pixel | "
             "shadow-ray tests | shadow tests per ray |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for recipe in recipes():
        if names and recipe.stem not in names:
            continue
        say(f"final renders of {recipe.stem} at {size} px ...")
        cases = recipe_cases(recipe, size, tmp, solos)
        alternate(cases, runs, say)
        floor, cut, full = cases[0], cases[1], cases[-1]
        solo = cases[2:-1]
        ratio = full.wall / cut.wall
        cpu_ratio = full.cpu / cut.cpu
        spread = (f"{min(c.wall / cut.wall for c in solo):.2f}-{max(c.wall / cut.wall for c in solo):.2f} "
                  f"({', '.join(c.label.split()[-1] for c in solo)})") if solo else "-"
        layers = len([layer for layer in pipeline.load(str(recipe)).layers if layer.enabled])
        table.append(f"| {recipe.stem} | {layers} | {full.groups} | {floor.wall:.1f} | {cut.wall:.1f} | "
                     f"{full.wall:.1f} | {ratio:.2f} | {cpu_ratio:.2f} | {spread} | "
                     f"{'pass' if max(ratio, cpu_ratio) <= TARGET_RATIO else 'FAIL'} (<= {TARGET_RATIO:g}) |")
        for c in cases:
            px, rays = c.stat("pixels"), c.stat("rays")
            where.append(f"| {recipe.stem} | {c.label} | {c.cpu:.1f} | {px:.0f} | {c.stat('samples'):.0f} | "
                         f"{c.stat('samples') / px:.2f} | {rays:.0f} | {rays / px:.2f} | {c.stat('shadow'):.0f} | "
                         f"{c.stat('shadow') / rays:.1f} |")
    return ["## Final renders: all layers against the first layer", "",
            f"`render RECIPE --width {size} --height {size}` (final quality) of each bundled recipe and "
            "bench/blue-70.yaml, cut four ways: the floor (the base alone, no paint layers), `--only 1` (the base and "
            "the first layer), `--solo k` (the base and layer k alone) and all layers. Wall seconds of povray "
            f"(the compile, cached, is outside), median of {runs} alternating runs; CPU is povray's own CPU-seconds. "
            f"Target: all layers <= {TARGET_RATIO:g}x `--only 1`.", ""] + table + [
            "", "### Where the time goes (povray's statistics; the same in every run)", "",
            "Pixels include antialiasing's extra row and column; AA samples are the extra camera rays "
            "antialiasing shot; rays are every ray traced (camera, AA, reflected, refracted, transmitted); "
            "shadow-ray tests are what the area lights cost.", ""] + where


# -- the oblique view against the front view ---------------------------------------------------------

VIEW_RECIPE = ROOT / "recipes" / "blue-50.yaml"
QUALITIES = ("draft", "preview", "final")


def views_section(size: int, runs: int, tmp: str, say) -> List[str]:
    """blue-50 in the front and the oblique view at each quality, rendered alternately: the oblique
    view's depth groups (its parallax budget, eye/depthgroups.py) decide what it costs."""
    table = ["| quality | front groups | oblique groups | front s | oblique s | oblique / front (wall) | "
             "oblique / front (CPU) | target |", "|---|---|---|---|---|---|---|---|"]
    for quality in QUALITIES:
        say(f"front and oblique views of {VIEW_RECIPE.stem} at {quality} quality, {size} px ...")
        cases = [Case(view, VIEW_RECIPE, Options(width=size, height=size, quality=quality, view=view),
                      f"{tmp}/{VIEW_RECIPE.stem}-{quality}-{view}.png") for view in ("front", "oblique")]
        alternate(cases, runs, say)
        front, oblique = cases
        wall, cpu = oblique.wall / front.wall, oblique.cpu / front.cpu
        table.append(f"| {quality} | {front.groups} | {oblique.groups} | {front.wall:.1f} | {oblique.wall:.1f} | "
                     f"{wall:.2f} | {cpu:.2f} | {'pass' if max(wall, cpu) <= TARGET_RATIO else 'FAIL'} "
                     f"(<= {TARGET_RATIO:g}) |")
    return ["## The oblique view against the front view", "",
            f"`render {VIEW_RECIPE.relative_to(ROOT)} --width {size} --height {size} --quality Q --view V`, "
            f"povray alone, median of {runs} alternating runs (wall), and povray's CPU-seconds. "
            f"Target: oblique <= {TARGET_RATIO:g}x front at every quality.", ""] + table


# -- the tear meniscus ------------------------------------------------------------------------------------

MENISCUS_RECIPE = ROOT / "recipes" / "green-30.yaml"
MENISCUS_LIDS = LidsSpec(upper=1.0, lower=-1.0)     # half closed: the margins 2 mm apart, over the cornea
MENISCUS_WIDTH = 192                                # the final render's width (4:3, as an iris camera's)


def meniscus_section(size: int, runs: int, tmp: str, say) -> List[str]:
    """A half-closed eye with and without its tear meniscus (IC_TearMeniscus, a clear dielectric
    shell), rendered alternately: final quality under the studio lights, and as the iris-camera
    catalog renders (preview, NIR, the camera's LEDs, 640 x 480)."""
    recipe = pipeline.load(str(MENISCUS_RECIPE))
    recipe = replace(recipe, render=replace(recipe.render, lids=MENISCUS_LIDS))
    table = ["| render | without s | with s | with / without (wall) | without CPU s | with CPU s | "
             "with / without (CPU) | rays without | rays with |", "|---|---|---|---|---|---|---|---|---|"]
    for label, opts in ((f"final {size} x {size * 3 // 4}, studio", Options(width=size, height=size * 3 // 4, quality="final")),
                        ("preview 640 x 480, NIR, camera LEDs", Options(width=640, height=480, quality="preview",
                                                                        nir=True, lighting="camera"))):
        say(f"the tear meniscus: {label} ...")
        stem = label.split(",")[0].replace(" ", "")
        cases = [Case("without", MENISCUS_RECIPE, opts, f"{tmp}/meniscus-{stem}-without.png", loaded=recipe,
                      drop="IC_TearMeniscus"),
                 Case("with", MENISCUS_RECIPE, opts, f"{tmp}/meniscus-{stem}-with.png", loaded=recipe)]
        alternate(cases, runs, say)
        without, with_ = cases
        table.append(f"| {label} | {without.wall:.1f} | {with_.wall:.1f} | {with_.wall / without.wall:.2f} | "
                     f"{without.cpu:.2f} | {with_.cpu:.2f} | {with_.cpu / without.cpu:.2f} | "
                     f"{without.stat('rays'):.0f} | {with_.stat('rays'):.0f} |")
    return ["## The tear meniscus", "",
            f"{MENISCUS_RECIPE.relative_to(ROOT)} with `render: lids: {{upper: {MENISCUS_LIDS.upper:g}, lower: "
            f"{MENISCUS_LIDS.lower:g}}}` (a half-closed eye: the meniscus along both margins, near the cornea), "
            "without the meniscus (its `IC_TearMeniscus` line left out of the scene) and with it. Wall seconds of "
            f"povray, median of {runs} alternating runs; CPU is povray's own CPU-seconds; rays: every ray traced.",
            ""] + table


# -- exact and optimised against layers -----------------------------------------------------------------

def render_once(opts: Options, out: str) -> float:
    scene = pipeline.resolve(pipeline.load(str(LAYERS_RECIPE)), opts)
    text = pipeline.emit(scene)
    t0 = time.perf_counter()
    pipeline.render_scene(scene, text, out)
    return time.perf_counter() - t0


def composite_time(n: int, size: int) -> float:
    """Seconds to build the optimised scene's composites from nothing (a fresh cache)."""
    with tempfile.TemporaryDirectory() as cache:
        old = os.environ.get("IRISCOMPILE_CACHE")
        os.environ["IRISCOMPILE_CACHE"] = cache
        try:
            recipe = pipeline.load(str(LAYERS_RECIPE))
            t0 = time.perf_counter()
            pipeline.resolve(recipe, Options(width=size, height=size, selection=selection(n)))
            return time.perf_counter() - t0
        finally:
            if old is None:
                del os.environ["IRISCOMPILE_CACHE"]
            else:
                os.environ["IRISCOMPILE_CACHE"] = old


def layers_section(size: int, exact_size: int, tmp: str, say) -> tuple:
    small = dict(width=exact_size, height=exact_size, quality="preview", antialias=0.3)
    rows = []
    for n in LAYER_COUNTS:
        say(f"layers {n}: preview 400 px, exact and optimised at {exact_size} px ...")
        prev = render_once(Options(selection=selection(n), width=400, height=400, quality="preview"),
                           f"{tmp}/prev-{n}.png")
        ex = render_once(Options(selection=selection(n), exact=True, **small), f"{tmp}/ex-{n}.png")
        so = render_once(Options(selection=selection(n), **small), f"{tmp}/so-{n}.png")
        diff = compare(f"{tmp}/so-{n}.png", f"{tmp}/ex-{n}.png")
        rows.append(dict(n=n, prev=prev, exact=ex, small_opt=so, rms=diff.rms, fail=diff.fail_fraction,
                         passed=diff.passed, comp=composite_time(n, size)))
    one = rows[0]
    lines = ["## Exact and optimised scenes against layers", "",
             f"bench/blue-70.yaml cut with `--only 1-N`, one run each. Exact (every layer its own cone) and optimised "
             f"at {exact_size} px, point lights, antialiasing 0.3: the exact scene at {size} px final takes hours. "
             "Difference: optimised against exact (golden limits: rms 0.01, 0.5% of pixels past 0.1). Composite: "
             f"building the {size} px optimised scene's 2D composites from an empty cache.", "",
             "| layers | preview 400 px s | exact s | exact x 1 layer | optimised s | exact / optimised | rms | "
             "pixels past 0.1 | golden limits | composite s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']} | {r['prev']:.2f} | {r['exact']:.2f} | {r['exact'] / one['exact']:.1f} | "
                     f"{r['small_opt']:.2f} | {r['exact'] / r['small_opt']:.1f} | {r['rms']:.4f} | "
                     f"{100 * r['fail']:.2f}% | {'pass' if r['passed'] else 'FAIL'} | {r['comp']:.2f} |")
    return lines, rows


# -- the other targets -----------------------------------------------------------------------------

def command_time(args, runs=5, **env) -> float:
    """Median wall seconds of `iriscompile ARGS` as a user's shell runs it: Python's start and
    imports included, bytecode cached (PYTHONDONTWRITEBYTECODE, set in some sandboxes, would make
    every run recompile the package: ~0.05 s that no user pays). One untimed run first."""
    return command_times(args, runs, **env)[0]


def command_times(args, runs=5, **env):
    """(median wall seconds, median CPU seconds) of `iriscompile ARGS`, as command_time runs it.
    The CPU-seconds (user + system, the process and its threads) hardly depend on how many other
    processes share the cores, as the wall time does."""
    import resource

    environ = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    environ.update(env)
    times, cpus = [], []
    for i in range(runs + 1):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "iriscompile", *args], cwd=ROOT, capture_output=True, text=True,
                           env=environ)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if i == 0:
            continue
        times.append(wall)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        if r.returncode != 0:
            raise SystemExit(f"iriscompile {' '.join(args)} failed:\n{r.stderr}")
    return statistics.median(times), statistics.median(cpus)


def other_section(tmp: str, preview_50: Optional[float]) -> List[str]:
    check_t = command_time(["check", str(LAYERS_RECIPE)])
    compile_t, compile_cpu = command_times(["compile", str(LAYERS_RECIPE), "-o", f"{tmp}/c.pov"])
    from iriscompile.eye import composite, kernel

    engine = "compiled kernel" if kernel.why_not() is None else f"numpy ({kernel.why_not()})"
    flatten_args = ["flatten", str(ROOT / "recipes" / "blue-50.yaml"), "-o", f"{tmp}/flat.png", "--size", "1024"]
    flatten_t, flatten_cpu = command_times(flatten_args)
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
    with tempfile.TemporaryDirectory() as cat:
        # Into an empty folder each time (a second expand into the same one writes nothing); every
        # file is fsynced, so the disk counts. The first run warms the caches, the second is timed.
        expand = [sys.executable, "-m", "iriscompile", "catalog", "expand",
                  str(ROOT / "recipes" / "catalogs" / "dataset-1000.yaml"), "-o"]
        for run in ("warm", "timed"):
            t0 = time.perf_counter()
            subprocess.run(expand + [f"{cat}/{run}"], cwd=ROOT, check=True, capture_output=True)
            expand_t = time.perf_counter() - t0
    lines = ["## Other timings (wall, Python start included, median of 5 unless noted)", "",
             f"2D compositing here: {engine}.", "",
             "| what | seconds | target |", "|---|---|---|",
             f"| `check` of a 70-layer recipe | {check_t:.3f} | < 0.3 |",
             f"| `compile` of a 70-layer recipe (textures exist) | {compile_t:.3f} | < 0.5 |",
             f"| the same, CPU-seconds (user + system, median of 5) | {compile_cpu:.3f} | |",
             f"| `flatten` of 50 layers at 1024 px, whole command (16-bit PNG written) | {flatten_t:.2f} | < 1 |",
             f"| the same, CPU-seconds (user + system, median of 5) | {flatten_cpu:.2f} | |",
             f"| the same with IRISCOMPILE_ENGINE=numpy, the fallback (median of 3) | {flatten_numpy_t:.2f} | |"]
    for name, t in core.items():
        lines.append(f"| `flatten` of 50 layers at 1024 px, compositing alone, {name} (median of 3) | {t:.3f} | |")
    lines.append(f"| the whole texture library (`textures --force`, one run) | {textures_t:.2f} | < 10 |")
    lines.append(f"| `catalog expand` of recipes/catalogs/dataset-1000.yaml, 1,000 items (one run) | {expand_t:.2f} | |")
    if preview_50 is not None:
        lines.append(f"| preview of 50 layers at 400 px (render alone, one run) | {preview_50:.2f} | < 3 |")
    return lines


def match_section(tmp: str) -> List[str]:
    """`match` on a 4000 px photo: the worked example's photo (the project's own, degraded render)
    enlarged to 4000 px wide inside a frame of skin, as a camera close-up of an eye would be: the
    detection alone (in this process, median of 3) and the whole match (one run, 6 renders)."""
    import OpenImageIO as oiio
    import numpy as np

    from iriscompile.files import store
    from iriscompile.match import detect, photograph

    src = oiio.ImageBuf(str(ROOT / "docs" / "match-photo.jpg"))
    eye = oiio.ImageBufAlgo.resize(src, roi=oiio.ROI(0, 2000, 0, 2000, 0, 1, 0, 3)).get_pixels(oiio.FLOAT)
    photo = np.empty((2800, 4000, 3), np.float32)
    photo[:] = np.array([0.80, 0.60, 0.50], np.float32)          # skin, in sRGB
    photo[400:2400, 1000:3000] = eye
    path = os.path.join(tmp, "eye-4000px.png")
    store.write_png(path, photo)
    image = photograph.read_photo(path)
    image = image * photograph.white_gains(photograph.patch_colour(image, 1000 + 19 * 2000 / 256, 400 + 19 * 2000 / 256))
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        found = detect.detect(image)
        times.append(time.perf_counter() - t0)
    whole = command_time(["match", path, "-o", os.path.join(tmp, "m.yaml"), "--force", "--rounds", "6",
                          "--white", f"{1000 + 19 * 2000 / 256:.0f},{400 + 19 * 2000 / 256:.0f}"], runs=1)
    return ["## match on a 4000 px photo", "",
            "The worked example's photo enlarged to 4000 x 2800 px in a frame of skin (the project's own "
            "image; real photos are measured by bench/realphotos.py).", "",
            "| what | seconds | target |", "|---|---|---|",
            f"| detection (`match.detect.detect`, median of 3; {found.how}) | {statistics.median(times):.2f} | 3 |",
            f"| the whole `match`, 6 renders (one run) | {whole:.1f} | 60 |"]


def povray_version() -> str:
    err = subprocess.run(["povray", "--version"], capture_output=True, text=True).stderr
    return next((ln.strip() for ln in err.splitlines() if ln.startswith("POV-Ray")), "POV-Ray")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2, help="alternating runs of each final render (default 2)")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--solos", type=int, default=3, help="how many single layers (--solo k) per recipe")
    ap.add_argument("--recipe", action="append", metavar="NAME", help="only this recipe (repeatable)")
    ap.add_argument("--exact-size", type=int, default=96)
    ap.add_argument("--quick", action="store_true", help="one run, small images, no catalog (a smoke test)")
    ap.add_argument("--no-final", action="store_true")
    ap.add_argument("--no-views", action="store_true", help="skip the oblique against front section")
    ap.add_argument("--no-layers", action="store_true")
    ap.add_argument("--no-meniscus", action="store_true", help="skip the tear meniscus section")
    ap.add_argument("--no-other", action="store_true")
    ap.add_argument("--no-catalog", action="store_true")
    ap.add_argument("--no-match", action="store_true")
    ap.add_argument("--dataset-items", type=int, default=500, metavar="N",
                    help="items of recipes/catalogs/dataset-1000.yaml built to extrapolate a 10,000-item "
                         "catalog (default 500; 0: not measured)")
    ap.add_argument("--output", default=str(ROOT / "bench" / "results.md"))
    a = ap.parse_args(argv)
    if a.quick:
        a.runs, a.size, a.exact_size, a.solos, a.no_catalog, a.dataset_items = 1, 128, 64, 1, True, 0

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    tmp = tempfile.mkdtemp(prefix="bench-")
    lines = [f"# Benchmark ({datetime.date.today().isoformat()})", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
             f"{povray_version()}. Load average at start: {os.getloadavg()[0]:.2f}.", ""]

    def write(text_lines) -> None:
        out = Path(a.output)
        tmp_out = out.with_suffix(".md.tmp")
        tmp_out.write_text("\n".join(text_lines) + "\n")
        os.replace(tmp_out, out)

    def section(name, make):
        """One section of the report, printed as soon as it is measured (the whole takes long); a
        section that fails (another change half made in a shared checkout) is reported, not fatal."""
        try:
            body = make()
        except Exception as e:       # noqa: BLE001 - the report is still written
            body = [f"## {name}", "", f"Not measured: {type(e).__name__}: {e}"]
        say("\n".join(body))
        lines.extend(body + [""])
        write(lines)            # what is measured so far, in case the rest is stopped

    if not a.no_final:
        section("Final renders", lambda: final_section(a.size, a.runs, a.solos, a.recipe, tmp, say))
    if not a.no_views:
        section("The oblique view against the front view", lambda: views_section(a.size, a.runs, tmp, say))
    if not a.no_meniscus:
        section("The tear meniscus", lambda: meniscus_section(MENISCUS_WIDTH, a.runs, tmp, say))
    if not a.no_catalog:
        def catalog():
            say("catalog ...")
            sys.path.insert(0, str(ROOT / "bench"))
            import catalog_bench

            out = ["## Catalog throughput", ""]
            catalog_bench.run(out, dataset=a.dataset_items)
            import catalog_identity        # the same files as the branch point's build

            out.append("")
            catalog_identity.run(out)
            return out
        section("Catalog throughput", catalog)
    rows: list = []
    if not a.no_layers:
        def layers():
            body, found = layers_section(a.size, a.exact_size, tmp, say)
            rows.extend(found)
            return body
        section("Exact and optimised scenes against layers", layers)
    if not a.no_other:
        say("check / compile / flatten / textures ...")
        preview_50 = next((r["prev"] for r in rows if r["n"] == 50), None)
        section("Other timings", lambda: other_section(tmp, preview_50))
    if not a.no_match:
        say("match on a 4000 px photo ...")
        section("match on a 4000 px photo", lambda: match_section(tmp))
    lines.append(f"Load average at the end: {os.getloadavg()[0]:.2f}.")
    print("\n".join(lines))
    write(lines)
    say(f"wrote {a.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
