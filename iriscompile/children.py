"""The child processes this process runs (povray, a catalog build's item commands), so that a
signal to iriscompile reaches them, and so that they die with it.

A signal is delivered to Python's main thread only; children started by worker threads (the
frames of `progression`, the items of `catalog build`) would otherwise go on rendering and writing
after their parent was told to stop, and the parent would wait for them before it could exit.
`cli.main`'s handlers call `stop_all` first. Each child also asks Linux to send it a signal when
its parent dies (PR_SET_PDEATHSIG), which covers SIGKILL, the one signal nothing can catch.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from typing import Callable, Dict, Sequence

_LOCK = threading.Lock()
_LIVE: Dict[int, "tuple[subprocess.Popen, bool]"] = {}      # pid -> (process, leads its own group)


def register(proc: subprocess.Popen, own_group: bool = False) -> None:
    with _LOCK:
        _LIVE[proc.pid] = (proc, own_group)


def unregister(proc: subprocess.Popen) -> None:
    with _LOCK:
        _LIVE.pop(proc.pid, None)


def stop_all(signum: int = signal.SIGTERM, groups_only: bool = False) -> None:
    """A process group of its own (povray) is killed outright; another child (an iriscompile
    command) gets `signum`, so that it cleans up as its parent does."""
    with _LOCK:
        live = list(_LIVE.values())
    for proc, own_group in live:
        if proc.poll() is not None or (groups_only and not own_group):
            continue
        try:
            if own_group:
                os.killpg(proc.pid, signal.SIGKILL)
            else:
                proc.send_signal(signum)
        except (ProcessLookupError, PermissionError):
            pass


def die_with_parent(signum: int = signal.SIGTERM) -> Callable[[], None]:
    """A preexec_fn: in the child, before exec, ask for `signum` when the parent dies."""
    def preexec() -> None:
        if sys.platform.startswith("linux"):
            try:
                import ctypes

                ctypes.CDLL(None, use_errno=True).prctl(1, int(signum))  # PR_SET_PDEATHSIG
            except (OSError, AttributeError):
                pass
    return preexec


def run(argv: Sequence[str], *, cwd: str, timeout: float) -> subprocess.CompletedProcess:
    """subprocess.run(argv) with stdout discarded and stderr kept (text), registered while it
    runs, and dying with this process."""
    proc = subprocess.Popen(list(argv), cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, text=True, errors="replace",
                            preexec_fn=die_with_parent(signal.SIGTERM))
    register(proc)
    try:
        try:
            _, err = proc.communicate(timeout=timeout)
        except BaseException:
            _stop(proc)
            raise
    finally:
        unregister(proc)
    return subprocess.CompletedProcess(proc.args, proc.returncode, None, err)


def _stop(proc: subprocess.Popen) -> None:
    """A child stopped: asked to end, then killed if it has not within 5 s."""
    proc.terminate()
    try:
        proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()


def run_lines(argv: Sequence[str], *, cwd: str, timeout: float,
              line: Callable[[str], None]) -> subprocess.CompletedProcess:
    """As `run`, but the child's standard output is handed to `line` a line at a time as it comes
    (a batch of catalog items reports each item as it ends). Past `timeout` seconds the child is
    stopped and subprocess.TimeoutExpired raised."""
    import tempfile

    with tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace") as err:
        proc = subprocess.Popen(list(argv), cwd=cwd, stdout=subprocess.PIPE, stderr=err,
                                stdin=subprocess.DEVNULL, text=True, errors="replace",
                                preexec_fn=die_with_parent(signal.SIGTERM))
        register(proc)
        late = threading.Event()

        def stop() -> None:
            late.set()
            proc.terminate()

        timer = threading.Timer(timeout, stop)
        timer.daemon = True
        timer.start()
        try:
            try:
                for text in proc.stdout:
                    line(text)
                proc.wait()
            except BaseException:
                _stop(proc)
                raise
            finally:
                timer.cancel()
                proc.stdout.close()
        finally:
            unregister(proc)
        if late.is_set():
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                proc.kill()
            raise subprocess.TimeoutExpired(proc.args, timeout)
        err.seek(0)
        return subprocess.CompletedProcess(proc.args, proc.returncode, None, err.read())
