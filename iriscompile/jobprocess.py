"""One job's commands, one after another, in one Python process:

    python -m iriscompile.jobprocess [--timeout SECONDS] '[["render", "items/a.yaml", ...], ...]'

Each list is the argv of one `iriscompile` command (a `jobs.Step` without its leading
'iriscompile'), run through `cli.main` as if typed, in the current folder. A catalog item's three
commands would otherwise start Python and import numpy, OpenImageIO and the compiler three times:
about 0.25 CPU-s each, a sixth of a 192 px preview item (bench/catalog_bench.py). The commands are
exactly the ones build.mk runs one by one, so make and `catalog build` still agree.

Like `a && b && c` in a shell: it stops at the first command whose status is not 0 (a usage
error, `--help`'s 0 goes on), with that status. Its message is on standard error as usual, followed
by one line `iriscompile-jobprocess: failed step k` (k from 0) that runner.run_job reads to say
which command it was. A command that crashes (a bug) prints its traceback and counts as status 1;
one that runs past `--timeout` seconds is stopped (povray with it) with status 124.
"""
from __future__ import annotations

import json
import signal
import sys
import traceback
from typing import List, Optional

FAILED_STEP = "iriscompile-jobprocess: failed step "
TIMED_OUT = 124                 # as coreutils' timeout(1)


class _StepTimeout(BaseException):
    """Raised in the main thread by SIGALRM: not an Exception, so no command's handler keeps it."""


def _usage() -> int:
    print("usage: python -m iriscompile.jobprocess [--timeout SECONDS] JSON-LIST-OF-ARGV-LISTS", file=sys.stderr)
    return 2


def _parse(args: List[str]):
    timeout = None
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
        steps = json.loads(args[0])
    except ValueError:
        return None
    if not isinstance(steps, list) or not all(isinstance(s, list) and all(isinstance(a, str) for a in s)
                                              for s in steps):
        return None
    return timeout, steps


def run_step(command_main, step: List[str], timeout: Optional[float]) -> int:
    """One command's exit status, whatever way it ends."""
    from . import children

    def expired(signum, frame):
        children.stop_all(signal.SIGTERM)          # povray (its own group) is killed outright
        raise _StepTimeout()

    previous = signal.signal(signal.SIGALRM, expired) if timeout else None
    if timeout:
        signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        return command_main(step)
    except SystemExit as e:            # argparse: 2 for a usage error, 0 for --help
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    except _StepTimeout:
        print(f"iriscompile: `iriscompile {' '.join(step)}` ran past {timeout:g} s and was stopped",
              file=sys.stderr)
        return TIMED_OUT
    except KeyboardInterrupt:
        return 130
    except Exception:                  # a bug in a command: its traceback, then which command it was
        traceback.print_exc()
        return 1
    finally:
        if timeout:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


def main(argv: Optional[List[str]] = None) -> int:
    from .cli import main as command_main

    parsed = _parse(sys.argv[1:] if argv is None else list(argv))
    if parsed is None:
        return _usage()
    timeout, steps = parsed
    for k, step in enumerate(steps):
        status = run_step(command_main, step, timeout)
        if status != 0:
            sys.stderr.flush()
            print(f"{FAILED_STEP}{k}", file=sys.stderr)
            return status
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
