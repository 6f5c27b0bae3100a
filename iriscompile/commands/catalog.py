"""`iriscompile catalog expand|build|truth|index`: many distinct irises from a CATALOG.yaml.

    catalog expand CATALOG.yaml -o DIR     one standalone recipe per item + DIR/build.mk (make -C DIR -f build.mk -j6: 3 per core)
    catalog build  CATALOG.yaml -o DIR     the same, rendered here: parallel, resumable, with progress
         ... --scheduler tcp://HOST:8786     or every item a task on a Dask cluster (docs/cluster.md)
    catalog item   DIR/items/NAME.yaml ... [--nir]   expanded items, every stage, together (build.mk's rule)
    catalog truth  RECIPE -o SIDECAR.json --mask MASK.png [--highlight H.png --image IMAGE.png]
                                           one item's ground truth (a build step)
    catalog index  DIR                     contact sheet + index.html + annotations.json (COCO) of a built catalog
"""
from __future__ import annotations

import argparse
import math
import shlex
import sys
import time

from iriscompile.catalog.runner import BATCH, JOBS_PER_CORE, default_jobs
from iriscompile.commands.common import positive_int, ranged


def configure(p) -> None:
    sub = p.add_subparsers(dest="catalog_command", metavar="SUBCOMMAND")
    e = sub.add_parser("expand", help="write one standalone recipe per item and DIR/build.mk")
    b = sub.add_parser("build", help="expand, then render every item here (parallel, resumable)")
    for q in (e, b):
        q.add_argument("catalog", metavar="CATALOG.yaml")
        q.add_argument("-o", "--output", metavar="DIR", required=True)
        q.add_argument("--width", type=positive_int, help="image width in pixels (written into every item)")
        q.add_argument("--height", type=positive_int, help="image height in pixels")
        q.add_argument("--quality", choices=("draft", "preview", "final"), help="render quality of every item")
        q.add_argument("--nir", action="store_true", default=None, help="also a near-infrared-like grey render")
        q.add_argument("--count", type=ranged(1, 100_000), help="only this many of the catalog's items (random order: "
                                                          "the first of its draw)")
        q.add_argument("--batch", type=ranged(1, 256), default=BATCH,
                       help=f"items built together by one process and its povray runs (default {BATCH}; "
                            + ("one build.mk rule each)" if q is e else "smaller ones at the end of the build)"))
    b.add_argument("--jobs", "-j", type=ranged(1, 256), default=None,
                   help=f"jobs (batches of --batch items) run at once, each povray on one thread (default: "
                        f"{JOBS_PER_CORE} per core, as povray mostly waits)")
    b.add_argument("--no-index", action="store_true", help="skip the contact sheet and index.html")
    where = b.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", type=_address,
                       help="render on a Dask cluster: its scheduler, e.g. tcp://10.0.0.5:8786 (docs/cluster.md)")
    where.add_argument("--scheduler-file", metavar="FILE", help="the same, from a Dask scheduler file")
    t = sub.add_parser("truth", help="label render -> sidecar JSON + mask PNG for one recipe")
    t.add_argument("recipe", metavar="RECIPE")
    t.add_argument("-o", "--output", metavar="SIDECAR.json", required=True)
    t.add_argument("--mask", metavar="MASK.png", required=True)
    t.add_argument("--label", metavar="LABEL.png", help="also keep the label render")
    t.add_argument("--highlight", metavar="HIGHLIGHT.png",
                   help="also a highlight mask: where the cornea's reflection of the lights dominates --image")
    t.add_argument("--image", metavar="IMAGE.png", help="the recipe's render, that --highlight is measured against")
    t.add_argument("--deps", metavar="FILE.d")
    t.add_argument("--threads", type=ranged(0, 1024), default=1)
    it = sub.add_parser("item", help="build expanded items together: their renders, NIR renders and ground truth "
                                     "(build.mk's step)")
    it.add_argument("item", metavar="DIR/items/NAME.yaml", nargs="+")
    it.add_argument("--skip-up-to-date", action="store_true",
                    help="leave the items that are up to date alone, as `catalog build` does (build.mk's batches)")
    it.add_argument("--nir", action="store_true", help="also the near-infrared-like render")
    it.add_argument("--threads", type=ranged(0, 1024), default=1)
    it.add_argument("--timeout", type=ranged(0.1, 864000, integer=False, unit=" s"), default=3600,
                    help="stop each povray run after this many seconds")
    i = sub.add_parser("index", help="contact sheet (sheet.png), index.html and annotations.json (COCO) of a built catalog folder")
    i.add_argument("folder", metavar="DIR")


def run(args) -> int:
    from iriscompile.diagnostics import UserError

    from iriscompile.files.store import claim

    cmd = getattr(args, "catalog_command", None)
    if cmd is None:                  # usage (exit 2), as a missing command is for `iriscompile` itself
        from iriscompile.diagnostics import format_error
        print(format_error("catalog needs a subcommand: expand, build, item, truth or index",
                           "e.g. `iriscompile catalog expand recipes/catalogs/example.yaml -o build/catalog`"),
              file=sys.stderr)
        return 2
    # Inputs are never outputs: the catalog (or a recipe) is not the folder (or a file) written.
    if cmd in ("expand", "build"):
        claim([args.catalog], [args.output])
    elif cmd == "truth":
        from iriscompile.diagnostics import format_error
        from iriscompile.pipeline import load
        from iriscompile.commands.common import recipe_inputs

        if bool(args.highlight) != bool(args.image):      # usage: one without the other means nothing
            print(format_error("catalog truth: --highlight and --image go together",
                               "the highlight mask is where the cornea's reflection dominates that render"),
                  file=sys.stderr)
            return 2
        claim(recipe_inputs(load(args.recipe)) + ([args.image] if args.image else []),
              [args.output, args.mask, args.label, args.highlight, args.deps])
    if cmd == "expand":
        return _expand(args)
    if cmd == "build":
        return _build(args)
    if cmd == "truth":
        from iriscompile.catalog.groundtruth import ground_truth
        ground_truth(args.recipe, args.output, args.mask, args.label, highlight=args.highlight, image=args.image,
                     threads=args.threads, deps=args.deps)
        return 0
    if cmd == "item":
        return _items(args)
    if cmd == "index":
        from iriscompile.catalog.annotations import write_annotations
        from iriscompile.catalog.gallery import write_index
        try:
            path, n = write_annotations(args.folder)   # first: the index links it
        except UserError:
            write_index(args.folder)                   # the sheet and the page all the same
            raise
        sheet, html = write_index(args.folder)
        print(f"wrote {sheet}, {html} and {path} (COCO, {n} images)")
        return 0
    raise AssertionError(f"catalog subcommand {cmd!r} has no branch")      # argparse allows only the above


def _items(args) -> int:
    """`catalog item ITEM...`: the items built together (catalog.item.build_items); a failing item
    is reported by name as it fails and the others are built; exit 1 if one failed."""
    from iriscompile.catalog.item import build_items, error_lines, job_of_item
    from iriscompile.catalog.runner import up_to_date

    jobs = []
    for path in dict.fromkeys(args.item):
        job = job_of_item(path, args.nir, args.threads)
        if not (args.skip_up_to_date and up_to_date(job, "")):   # the job's paths are the folder's already
            jobs.append(job)
    failed = []

    def done(job, error) -> None:
        if error is not None:
            failed.append(job.name)
            print(error_lines(job, error), file=sys.stderr, flush=True)

    build_items(jobs, done, timeout=args.timeout)
    return 1 if failed else 0


def _prepare(args):
    from iriscompile.catalog.catalogdir import expand
    return expand(args.catalog, args.output, width=args.width, height=args.height, quality=args.quality,
                  nir=args.nir, count=args.count, batch=args.batch)


def _expand(args) -> int:
    start = time.monotonic()
    ex = _prepare(args)
    print(f"{len(ex.items)} items in {args.output}/items ({ex.written} files changed, "
          f"{time.monotonic() - start:.2f} s); render with: make -C {shlex.quote(args.output)} -f build.mk "
          f"-j{default_jobs()}")
    return 0


def _address(text: str) -> str:
    """--scheduler: its syntax checked before anything starts (an empty one is not "build here")."""
    from iriscompile.catalog.cluster import check_address

    try:
        return check_address(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _build(args) -> int:
    from iriscompile.catalog.runner import LocalRunner, build, ensure_library

    if args.scheduler is not None or args.scheduler_file is not None:
        return _build_on_cluster(args)
    ex = _prepare(args)
    ensure_library()
    res = build(ex.jobs, args.output, LocalRunner(args.jobs or default_jobs(), batch=args.batch),
                progress=_progress_bar())
    return _report(args, res)


def _build_on_cluster(args) -> int:
    """The same build, every item a task on a Dask cluster (iriscompile/catalog/cluster.py)."""
    from iriscompile.catalog.cluster import DaskRunner, connect, describe
    from iriscompile.catalog.runner import build, ensure_library

    client = connect(args.scheduler, args.scheduler_file)   # first: an unreachable scheduler fails fast
    try:
        ex = _prepare(args)
        ensure_library()       # here too: the dependency files name this machine's textures
        print(f"iriscompile: {describe(client)}", file=sys.stderr)
        res = build(ex.jobs, args.output, DaskRunner(client, batch=args.batch), progress=_progress_bar())
    finally:
        client.close(timeout=2)
    return _report(args, res)


def _report(args, res) -> int:
    print(f"{res.done} rendered, {res.skipped} already up to date, {len(res.failed)} failed "
          f"({res.seconds:.1f} s)", file=sys.stderr)
    for f in res.failed:
        print(f"iriscompile: error: {f}", file=sys.stderr)
    if not res.failed:
        from iriscompile.catalog.annotations import write_annotations
        path, n = write_annotations(args.output)
        print(f"wrote {path} (COCO, {n} images)", file=sys.stderr)
    if not args.no_index and not res.failed:
        from iriscompile.catalog.gallery import write_index
        sheet, html = write_index(args.output)
        print(f"wrote {sheet} and {html}", file=sys.stderr)
    return 1 if res.failed else 0


def _progress_bar():
    """A one-line bar on a terminal: done (rendered or up to date), failed, running, time left."""
    if not sys.stderr.isatty():
        return None

    ended = []

    def show(p) -> None:
        if ended:
            return
        width = 30
        fill = int(width * (p.done + p.failed) / max(p.total, 1))
        left = "?" if math.isnan(p.eta) else _clock(p.eta)
        failed = f", {p.failed} failed" if p.failed else ""
        sys.stderr.write(f"\r[{'#' * fill}{'.' * (width - fill)}] {p.done}/{p.total} items{failed}, "
                         f"{p.running} running, {_clock(p.elapsed)} elapsed, {left} left   ")
        if p.done + p.failed >= p.total:
            sys.stderr.write("\n")
            ended.append(True)
        sys.stderr.flush()

    return show


def _clock(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
