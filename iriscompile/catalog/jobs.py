"""Jobs: each Item as its stages (render, NIR render, ground truth) with their inputs and
outputs, relative to the catalog folder; nothing in a job refers to another. catalog/item.py
runs a job's stages; each stage also has the command line that does it alone."""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple
from iriscompile.lang.catalogspec import Item


@dataclass(frozen=True)
class Step:
    """One stage of a job: `kind` is image, nir or truth; argv the `iriscompile` command line that
    does the same stage alone; paths are relative to the catalog folder (or the job's prefix)."""
    argv: Tuple[str, ...]
    inputs: Tuple[str, ...]
    outputs: Tuple[str, ...]
    deps: str                       # the make dependency file the stage writes
    kind: str = "image"


@dataclass(frozen=True)
class Job:
    """One item, independent of every other: run `steps` in order in the catalog folder. Its paths
    and commands follow from its name, so they are computed when asked for: 100,000 jobs held by a
    build cost a few MB, not hundreds."""
    name: str
    with_nir: bool = False
    threads: int = 1
    prefix: str = ""                # "" (paths relative to the catalog folder) or build.mk's $(HERE)

    @property
    def recipe(self) -> str:        # items/NAME.yaml
        return f"{self.prefix}items/{self.name}.yaml"

    @property
    def image(self) -> str:         # images/NAME.png (RGB)
        return f"{self.prefix}images/{self.name}.png"

    @property
    def nir(self) -> Optional[str]:     # nir/NAME.png
        return f"{self.prefix}nir/{self.name}.png" if self.with_nir else None

    @property
    def clean_image(self) -> str:   # clean/images/NAME.png: the render before a `sensor:` block's faults
        return f"{self.prefix}clean/images/{self.name}.png"

    @property
    def clean_nir(self) -> str:     # clean/nir/NAME.png
        return f"{self.prefix}clean/nir/{self.name}.png"

    @property
    def sidecar(self) -> str:       # truth/NAME.json, written last
        return f"{self.prefix}truth/{self.name}.json"

    @property
    def mask(self) -> str:          # truth/NAME-mask.png
        return f"{self.prefix}truth/{self.name}-mask.png"

    @property
    def label(self) -> str:         # truth/NAME-label.png (the label render itself)
        return f"{self.prefix}truth/{self.name}-label.png"

    @property
    def highlight(self) -> str:     # truth/NAME-highlight.png (the cornea's reflection dominates: 255)
        return f"{self.prefix}truth/{self.name}-highlight.png"

    @property
    def steps(self) -> Tuple[Step, ...]:
        p, name, recipe = self.prefix, self.name, self.recipe
        t = ("--threads", str(self.threads))
        steps = [Step(("iriscompile", "render", recipe, "-o", self.image, "--deps", f"{p}deps/{name}.d") + t,
                      (recipe,), (self.image,), f"{p}deps/{name}.d")]
        if self.with_nir:
            steps.append(Step(("iriscompile", "render", recipe, "--nir", "-o", self.nir,
                               "--deps", f"{p}deps/{name}.nir.d") + t, (recipe,), (self.nir,), f"{p}deps/{name}.nir.d",
                              "nir"))
        # the highlight mask is measured against the RGB render, made by the first step
        steps.append(Step(("iriscompile", "catalog", "truth", recipe, "-o", self.sidecar, "--mask", self.mask,
                           "--label", self.label, "--highlight", self.highlight, "--image", self.image,
                           "--deps", f"{p}deps/{name}.truth.d") + t, (recipe, self.image),
                          (self.mask, self.highlight, self.label, self.sidecar), f"{p}deps/{name}.truth.d", "truth"))
        return tuple(steps)

    @property
    def outputs(self) -> Tuple[str, ...]:
        return tuple(o for s in self.steps for o in s.outputs)


def make_job(name: str, nir: bool, threads: int = 1, prefix: str = "") -> Job:
    return Job(name, bool(nir), threads, prefix)


def plan(items: Sequence[Item], nir: bool, threads: int = 1) -> List[Job]:
    return [make_job(it.name, nir, threads) for it in items]


# ---------------------------------------------------------------------------------------------
# Writing the expansion
