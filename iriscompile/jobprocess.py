"""One job's commands, one after another, in one Python process:

    python -m iriscompile.jobprocess '[["render", "items/a.yaml", ...], ["catalog", "truth", ...]]'

Each list is the argv of one `iriscompile` command (a `jobs.Step` without its leading
'iriscompile'), run through `cli.main` as if typed, in the current folder. A catalog item's three
commands would otherwise start Python and import numpy, OpenImageIO and the compiler three times:
about 0.25 CPU-s each, a sixth of a 192 px preview item (bench/catalog_bench.py). The commands are
exactly the ones build.mk runs one by one, so make and `catalog build` still agree.

Stops at the first command that fails, with that command's exit status; its message is on
standard error as usual, followed by one line `iriscompile-jobprocess: failed step k` (k from 0)
that runner.run_job reads to say which command it was.
"""
from __future__ import annotations

import json
import sys
from typing import List, Optional

FAILED_STEP = "iriscompile-jobprocess: failed step "


def main(argv: Optional[List[str]] = None) -> int:
    from .cli import main as command_main

    args = sys.argv[1:] if argv is None else argv
    try:
        steps = json.loads(args[0]) if len(args) == 1 else None
    except ValueError:
        steps = None
    if not isinstance(steps, list) or not all(isinstance(s, list) and all(isinstance(a, str) for a in s)
                                              for s in steps):
        print("usage: python -m iriscompile.jobprocess JSON-LIST-OF-ARGV-LISTS", file=sys.stderr)
        return 2
    for k, step in enumerate(steps):
        status = command_main(step)
        if status != 0:
            sys.stderr.flush()
            print(f"{FAILED_STEP}{k}", file=sys.stderr)
            return status
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
