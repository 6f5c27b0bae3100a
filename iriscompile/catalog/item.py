"""One catalog item's work, as one library call: the RGB render, the NIR render (when the catalog
asks for it) and the ground truth, each with its make dependency file, the sidecar last.

`catalog build` runs it in a process of its own per item (jobprocess.py), a Dask worker does the
same in a private folder, and build.mk runs `iriscompile catalog item ITEM.yaml`, which calls it
too: one path for all three. The item's recipe is read and checked once.

Paths are the job's own: relative to the current folder (prefix "") or absolute (build.mk's).
A stage that fails is named in the error, with the command line that does the same stage alone.
"""
from __future__ import annotations

import os
from contextlib import contextmanager
from dataclasses import replace
from typing import List

from iriscompile import pipeline
from iriscompile.catalog.groundtruth import finish_truth, truth_passes
from iriscompile.catalog.jobs import Job, Step
from iriscompile.compiler.buildinputs import write_deps
from iriscompile.diagnostics import UserError
from iriscompile.files.store import claim
from iriscompile.model import Options, Recipe

def item_inputs(recipe: Recipe) -> list:
    """The files an item's recipe names (itself and its `file:` textures): never an output."""
    folder = os.path.dirname(os.path.abspath(recipe.path))
    return [recipe.path] + [os.path.join(folder, c.file) for layer in recipe.layers
                            for c in layer.components if c.file]


def build_item(job: Job, *, timeout: float = 3600) -> List[str]:
    """Every stage of `job`: the scenes of all its passes resolved first (image, NIR, label,
    highlight), then rendered in as few povray processes as POV-Ray allows (pipeline.render_passes:
    one at preview, where no pass is antialiased; two at final, the label passes needing flat
    colours), then the ground truth measured and the sidecar written last. Each povray run is
    stopped after `timeout` seconds. Returns povray's log of each run (its statistics)."""
    recipe = pipeline.load(job.recipe)
    claim(item_inputs(recipe), list(job.outputs) + [s.deps for s in job.steps])
    steps = {s.kind: s for s in job.steps}
    with _stage(job, steps["image"]):
        image = pipeline.resolve(recipe, Options())
        passes = [pipeline.Pass("image", image, pipeline.emit(image), job.image)]
    nir = None
    if "nir" in steps:
        with _stage(job, steps["nir"]):
            nir = pipeline.resolve(recipe, replace(Options(), nir=True))
            passes.append(pipeline.Pass("nir", nir, pipeline.emit(nir), job.nir))
    with _stage(job, steps["truth"]):
        truth = truth_passes(recipe, job.sidecar, job.label, highlight=True)
    try:
        logs = pipeline.render_passes(passes + truth.passes, threads=job.threads, timeout=timeout)
    except UserError as e:
        # label and highlight are the truth stage's passes; a failure before any pass, the first's
        step = steps.get(getattr(e, "name", "image"), steps["truth"])
        raise UserError(f"{job.name}: `{' '.join(step.argv)}` failed:\n{e.message}", e.hint) from None
    faults = clean = None
    if recipe.sensor is not None:       # the renders are the clean pictures: kept aside, then degraded
        from iriscompile.catalog import sensor
        with _stage(job, steps["image"]):
            clean = sensor.apply(recipe.sensor, [(job.image, job.clean_image, "image")]
                                 + ([(job.nir, job.clean_nir, "nir")] if nir is not None else []))
            faults = sensor.describe(recipe.sensor, clean, os.path.dirname(os.path.abspath(job.sidecar)))
    with _stage(job, steps["image"]):
        write_deps(steps["image"].deps, job.image, recipe, image)
    if nir is not None:
        with _stage(job, steps["nir"]):
            write_deps(steps["nir"].deps, job.nir, recipe, nir)
    with _stage(job, steps["truth"]):
        # the highlight mask is the clean render's; the quality measures are the degraded picture's
        finish_truth(recipe, truth, job.sidecar, job.mask, highlight=job.highlight,
                     image=clean[job.image] if clean else job.image, deps=steps["truth"].deps,
                     measured=job.image if clean else None, sensor=faults)
    return logs


@contextmanager
def _stage(job: Job, step: Step):
    """A failure inside names the stage, with the command line that does the same stage alone."""
    try:
        yield
    except UserError as e:
        raise UserError(f"{job.name}: `{' '.join(step.argv)}` failed:\n{e.message}", e.hint) from None


def job_of_item(item_path: str, nir: bool, threads: int) -> Job:
    """The job of an item file DIR/items/NAME.yaml, with paths under DIR as given."""
    folder, items = os.path.split(os.path.dirname(item_path))
    name, ext = os.path.splitext(os.path.basename(item_path))
    if items != "items" or ext != ".yaml":
        raise UserError(f"{item_path}: not an item of a catalog folder (DIR/items/NAME.yaml)",
                        "expand a catalog first: `iriscompile catalog expand CATALOG.yaml -o DIR`")
    return Job(name, bool(nir), threads, prefix=os.path.join(folder, "") if folder else "")
