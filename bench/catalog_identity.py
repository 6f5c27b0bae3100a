"""The same catalog from two checkouts: every picture's decoded pixels, and every mask, sidecar and
dependency file byte for byte. It says whether a change to how items are built (issue 26: an item's
passes as the frames of one povray run) changed anything a data-set user gets.

    python bench/catalog_identity.py [--before REV] [--size 128] [--quality Q ...] [--dataset N] [--jobs J]

A tiny catalog (two bundled recipes, NIR and truth; or with --dataset N the first N items of
recipes/catalogs/dataset-1000.yaml, every axis drawn) is built with this checkout and with the
checkout of REV (default: where this branch left main), each with an empty cache and `--jobs J`
(default 1: one job, so that a checkout that builds items in batches builds them together), then
compared: the whole folder `catalog build` writes, annotations.json and the index (thumbnails,
sheet.png, index.html) included. povray's own PNGs carry
the render date, so they are compared by pixels; the files iriscompile writes itself by bytes.
`run(report)` is for bench/run.py.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import List, Optional

ROOT = Path(__file__).resolve().parent.parent
RECIPES = ("brown-12", "blue-50")
POVRAY_PNGS = ("images", "nir")        # and truth/*-label.png: povray's renders
KERNEL = "iriscompile/eye/_kernel.so"


def build(checkout: Path, folder: Path, size: int, quality: str, dataset: int = 0, jobs: int = 1) -> Path:
    if dataset:
        cat = folder / "dataset.yaml"
        text = (ROOT / "recipes" / "catalogs" / "dataset-1000.yaml").read_text()
        text = re.sub(r"(?m)^count: \d+$", f"count: {dataset}", text)
        cat.write_text(text.replace("../", f"{ROOT}/recipes/"))
    else:
        cat = folder / "tiny.yaml"
        cat.write_text("catalog: 1\nname: tiny\n"
                       f"recipes: [{', '.join(f'{ROOT}/recipes/{r}.yaml' for r in RECIPES)}]\n"
                       "axes: {seed: [100]}\n")
    out = folder / "out"
    env = dict(os.environ, PYTHONPATH=str(checkout), IRISCOMPILE_CACHE=str(folder / "cache"))
    r = subprocess.run([sys.executable, "-m", "iriscompile", "catalog", "build", str(cat), "-o", str(out),
                        "--width", str(size), "--height", str(size), "--quality", quality, "--nir",
                        "--jobs", str(jobs)],
                       cwd=folder, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"the build with {checkout} failed:\n{r.stderr[-2000:]}")
    return out


def _deps_lines(path: Path, roots) -> List[str]:
    """A make dependency file's lines with the two builds' own folders named alike, and without
    the compiler's own source files (every build lists its checkout's modules: they differ by
    design between two versions), sorted."""
    text = path.read_text()
    for root, name in roots:
        text = text.replace(str(root), name)
    lines = (ln.rstrip(" \\") for ln in text.splitlines())     # the last of a list has no backslash
    return sorted(ln for ln in lines if "CHECKOUT/iriscompile/" not in ln)


def _kernel(old: Path) -> None:
    """The other checkout's C kernel: this checkout's library when kernel.c is the same (the same
    composites by construction), else built from its own kernel.c as `make` builds it, so that a
    change to the kernel is compared too."""
    source = KERNEL.replace("_kernel.so", "kernel.c")
    if not (ROOT / KERNEL).exists():
        return
    if (old / source).read_bytes() == (ROOT / source).read_bytes():
        shutil.copy(ROOT / KERNEL, old / KERNEL)
        return
    subprocess.run(["cc", "-O3", "-march=native", "-fno-math-errno", "-Wall", "-Wextra", "-shared", "-fPIC", "-o",
                    str(old / KERNEL), str(old / source), "-lm"], check=True, capture_output=True)


def differences(a: Path, b: Path, roots_a=(), roots_b=()) -> List[str]:
    """What differs between two catalog folders: pixels of povray's PNGs, bytes of the rest (the
    dependency files once the folders each build used are named alike)."""
    sys.path.insert(0, str(ROOT))
    from iriscompile.files.images import read_image
    import numpy as np

    names = sorted(str(p.relative_to(a)) for p in a.rglob("*") if p.is_file())
    other = sorted(str(p.relative_to(b)) for p in b.rglob("*") if p.is_file())
    out = [f"only in one: {n}" for n in sorted(set(names) ^ set(other))]
    for n in sorted(set(names) & set(other)):
        pa, pb = a / n, b / n
        if n.endswith(".png") and (n.split("/")[0] in POVRAY_PNGS or n.endswith("-label.png")):
            xa, xb = read_image(str(pa))[0], read_image(str(pb))[0]
            if xa.shape != xb.shape or not np.array_equal(xa, xb):
                out.append(f"pixels differ: {n}")
        elif n.endswith(".d"):
            if _deps_lines(pa, roots_a) != _deps_lines(pb, roots_b):
                out.append(f"dependencies differ: {n}")
        elif pa.read_bytes() != pb.read_bytes():
            out.append(f"bytes differ: {n}")
    return out


def branch_point() -> str:
    """Where this checkout's branch left main: the build before its changes."""
    r = subprocess.run(["git", "merge-base", "HEAD", "main"], cwd=ROOT, capture_output=True, text=True)
    return r.stdout.strip() or "main"


def compare(before: str = "main", size: int = 128, quality: str = "preview", dataset: int = 0,
            jobs: int = 1) -> tuple:
    with tempfile.TemporaryDirectory(prefix="catalog-identity-") as tmp:
        tmp = Path(tmp)
        old = tmp / "before-checkout"
        subprocess.run(["git", "worktree", "add", "--detach", str(old), before], cwd=ROOT, check=True,
                       capture_output=True)
        try:
            _kernel(old)
            (tmp / "a").mkdir()
            (tmp / "b").mkdir()
            a = build(old, tmp / "a", size, quality, dataset, jobs)
            b = build(ROOT, tmp / "b", size, quality, dataset, jobs)
            files = sum(1 for p in a.rglob("*") if p.is_file())
            return files, differences(a, b, [(old, "CHECKOUT"), (tmp / "a", "BUILD")],
                                      [(ROOT, "CHECKOUT"), (tmp / "b", "BUILD")])
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, capture_output=True)


def run(report: Optional[list] = None, before: Optional[str] = None, qualities=("preview", "final"), size: int = 128,
        dataset: int = 0, jobs: int = 1) -> bool:
    before = before or branch_point()
    lines = ["### The same catalog as before (bench/catalog_identity.py)", ""]
    same = True
    for q in qualities:
        files, diff = compare(before, size, q, dataset, jobs)
        same = same and not diff
        what = f"the first {dataset} items of dataset-1000.yaml" if dataset else f"{len(RECIPES)} items"
        lines.append(f"- {q}, {size} px, NIR and truth, {what}, --jobs {jobs}: {files} files against `{before}`'s build: "
                     + ("all identical (povray's PNGs by decoded pixels, the rest by bytes)" if not diff
                        else "DIFFERENT: " + "; ".join(diff[:8])))
    if report is not None:
        report.extend(lines)
    print("\n".join(lines))
    return same


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", help="the git revision to compare with (default: where this branch left main)")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--quality", action="append", choices=("draft", "preview", "final"))
    ap.add_argument("--dataset", type=int, default=0, metavar="N",
                    help="the first N items of recipes/catalogs/dataset-1000.yaml instead of the tiny catalog")
    ap.add_argument("--jobs", type=int, default=1, help="the builds' --jobs (default 1)")
    a = ap.parse_args(argv)
    return 0 if run(None, a.before, tuple(a.quality or ("preview", "final")), a.size, a.dataset, a.jobs) else 1


if __name__ == "__main__":
    sys.exit(main())
