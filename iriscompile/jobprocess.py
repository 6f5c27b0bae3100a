"""A batch of catalog items in a process of their own, in the current folder (the catalog folder,
or a worker's private copy of it):

    python -m iriscompile.jobprocess [--timeout SECONDS] '{"names": ["x-0001", "x-0002"], "nir": true, "threads": 1}'

(`"name": "x-0001"` for one item.) It runs `catalog.item.build_items`, the library call that
build.mk's `iriscompile catalog item` and a Dask worker run too. A process per batch keeps a crash,
a leak or a hang inside its items, and lets the build stop it (with the povray runs it started);
the batch shares one Python start and its povray runs (issue 26).

As each item ends, one line on standard output: {"item": NAME, "error": null} when it is built, or
{"item": NAME, "error": MESSAGE} (and the message on standard error) when it failed; the build
reads them to report progress and failures item by item. Exit status 0 when every item is done, 1
when one failed, 2 for bad arguments, 130 when interrupted.
"""
from __future__ import annotations

import json
import sys
from typing import List, Optional


def _usage() -> int:
    print("usage: python -m iriscompile.jobprocess [--timeout SECONDS] "
          "'{\"names\": [NAME, ...], \"nir\": BOOL, \"threads\": N}'", file=sys.stderr)
    return 2


def _good_name(name) -> bool:
    return isinstance(name, str) and bool(name) and "/" not in name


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
    if not isinstance(job, dict) or ("name" in job) == ("names" in job):
        return None
    names = [job["name"]] if "name" in job else job["names"]
    if (not isinstance(names, list) or not names or not all(_good_name(n) for n in names)
            or len(set(names)) != len(names) or not isinstance(job.get("nir", False), bool)
            or not isinstance(job.get("threads", 1), int) or not 0 <= job.get("threads", 1) <= 1024):
        return None
    return timeout, names, job


def main(argv: Optional[List[str]] = None) -> int:
    parsed = _parse(sys.argv[1:] if argv is None else list(argv))
    if parsed is None:
        return _usage()
    timeout, names, spec = parsed
    from iriscompile.cli import _one_blas_thread, main as guarded_main

    # Before catalog.item imports numpy: OpenBLAS reads its thread count when it loads, and its
    # threads spinning on tiny products were ~1 CPU-s of a cold blue-50 item's 3.8 (an item
    # started from a Python that never set it, as bench/catalog_bench.py's builds were).
    _one_blas_thread()
    from iriscompile.catalog.item import build_items, error_lines, error_text
    from iriscompile.catalog.jobs import make_job

    jobs = [make_job(name, spec.get("nir", False), spec.get("threads", 1)) for name in names]
    failed = []

    def done(job, error) -> None:
        message = None if error is None else error_text(job, error)
        if message is not None:
            failed.append(job.name)
            print(error_lines(job, error), file=sys.stderr, flush=True)
        sys.stdout.write(json.dumps({"item": job.name, "error": message}) + "\n")
        sys.stdout.flush()

    def action() -> int:
        build_items(jobs, done, timeout=timeout)
        return 1 if failed else 0

    return guarded_main(action=action)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
