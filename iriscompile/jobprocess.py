"""One catalog item in a process of its own, in the current folder (the catalog folder, or a
worker's private copy of it):

    python -m iriscompile.jobprocess [--timeout SECONDS] '{"name": "x-0001", "nir": true, "threads": 1}'

It runs `catalog.item.build_item`, the library call that build.mk's `iriscompile catalog item`
and a Dask worker run too. A process per item keeps a crash, a leak or a hang inside one item, and
lets the build stop it (with the povray runs it started). Exit status 0 when the item is done, 1
with a one-line reason when a stage failed, 2 for bad arguments, 130 when interrupted.
"""
from __future__ import annotations

import json
import sys
from typing import List, Optional


def _usage() -> int:
    print("usage: python -m iriscompile.jobprocess [--timeout SECONDS] "
          "'{\"name\": NAME, \"nir\": BOOL, \"threads\": N}'", file=sys.stderr)
    return 2


def _parse(args: List[str]):
    timeout = 3600.0
    if len(args) == 3 and args[0] == "--timeout":
        try:
            timeout = float(args[1])
        except ValueError:
            return None
        if not 0 < timeout <= 10 * 86400:
            return None
        args = args[2:]
    if len(args) != 1:
        return None
    try:
        job = json.loads(args[0])
    except ValueError:
        return None
    if (not isinstance(job, dict) or not isinstance(job.get("name"), str) or not job["name"]
            or "/" in job["name"] or not isinstance(job.get("nir", False), bool)
            or not isinstance(job.get("threads", 1), int) or not 0 <= job.get("threads", 1) <= 1024):
        return None
    return timeout, job


def main(argv: Optional[List[str]] = None) -> int:
    parsed = _parse(sys.argv[1:] if argv is None else list(argv))
    if parsed is None:
        return _usage()
    timeout, spec = parsed
    from iriscompile.cli import _one_blas_thread, main as guarded_main

    # Before catalog.item imports numpy: OpenBLAS reads its thread count when it loads, and its
    # threads spinning on tiny products were ~1 CPU-s of a cold blue-50 item's 3.8 (an item
    # started from a Python that never set it, as bench/catalog_bench.py's builds were).
    _one_blas_thread()
    from iriscompile.catalog.item import build_item
    from iriscompile.catalog.jobs import make_job

    job = make_job(spec["name"], spec.get("nir", False), spec.get("threads", 1))
    def action() -> int:
        build_item(job, timeout=timeout)
        return 0

    return guarded_main(action=action)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
