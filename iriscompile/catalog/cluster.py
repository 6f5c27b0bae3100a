"""`catalog build --scheduler ADDRESS`: every item a Dask task, on workers that may die.

    client = connect("tcp://10.0.0.5:8786")                       # or connect(scheduler_file=...)
    result = runner.build(jobs, "out/", DaskRunner(client))       # the same build as the local one

No shared filesystem: a task carries the item's standalone recipe text and the job's options
(`item_task`); a task is a batch of such items (runner.BATCH), and the worker builds them as the local
build does (`runner.run_batch`: one process, the fewest povray runs) in a private temporary folder and sends back the bytes of every output and the list of files
the renders depended on (`render_items`); the client writes them into DIR atomically, sidecar last,
and the dependency files with the client's own paths, so an item built on the cluster is up to
date for a local build and the reverse. Workers need iriscompile and povray, nothing else.

Faults, and who handles them:
- a worker that dies mid-task: the scheduler gives the task to another worker (Dask's
  `allowed-failures`, 3 by default, then KilledWorker: the item is reported failed);
- an item that fails (a povray error, a bad recipe): the task *returns* the failure, so Dask does not
  retry it; it is reported by name, the other items go on, and the build exits 1 at the end;
- an exception escaping the task (the worker itself in trouble) is retried `RETRIES` times;
- a worker whose iriscompile version, templates or texture manifest differ from the client's, or
  with no povray: the build stops with a message naming that worker;
- the scheduler unreachable (within CONNECT_TIMEOUT), or lost mid-build: a clear error; what was
  written stays, and the same command resumes.

Dask is imported only here, and only when a scheduler is given: the local build never imports it.
"""
from __future__ import annotations

import asyncio
import hashlib
import json
import logging
import os
import shutil
import socket
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Tuple

from iriscompile import __version__
from iriscompile.diagnostics import RecipeError, UserError
from iriscompile.files.deps import read_deps
from iriscompile.catalog.runner import BATCH, Finished, Runner, batches

CONNECT_TIMEOUT = 5          # seconds; with Python's start the error comes well within 10 s
TASKS_PER_THREAD = 2         # in flight per worker thread: one running, one queued behind it
RETRIES = 2                  # for exceptions that escape a task (not for failed items, not for deaths)
STEP_TIMEOUT = 3600          # seconds, for each command of a job on a worker


class ClusterLost(UserError):
    pass


# ---------------------------------------------------------------------------------------------
# What must match between the client and a worker


def _template_files() -> List[Path]:
    from iriscompile.files.places import template_files

    return template_files()


def _manifest_file() -> Path:
    from iriscompile.files.places import manifest_path

    return manifest_path()


def _texture_folder() -> str:
    from iriscompile.files.places import library_dir

    return str(library_dir().resolve())       # as the record names library textures: resolved


def _digest(files: List[Path]) -> str:
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0")
        try:
            h.update(f.read_bytes())
        except OSError:
            h.update(b"(missing)")
        h.update(b"\0")
    return h.hexdigest()[:16]


def fingerprint() -> Dict[str, str]:
    """What makes two machines render an item alike: the package version, the SDL templates and
    the texture manifest (from which every texture is generated, deterministically)."""
    return {"iriscompile": __version__, "templates": _digest(_template_files()),
            "manifest": _digest([_manifest_file()])}


def mismatch(here: Dict[str, str], client: Dict[str, str]) -> List[str]:
    """What differs, in words; empty when the worker may render for this client."""
    out = []
    if here["iriscompile"] != client["iriscompile"]:
        out.append(f"iriscompile {here['iriscompile']} there, {client['iriscompile']} on the client")
    if here["templates"] != client["templates"]:
        out.append("its POV-Ray templates differ from the client's")
    if here["manifest"] != client["manifest"]:
        out.append("its texture manifest differs from the client's")
    return out


# ---------------------------------------------------------------------------------------------
# The task: on the worker


def item_task(job, folder: str, client_fingerprint: Dict[str, str]) -> dict:
    """Everything a worker needs for one item: its name, its standalone recipe's text, the texture
    files of its own that the recipe names (copied beside the items by `expand`), whether to render
    NIR, and the client's fingerprint. Plain data: small, and no paths of the client's."""
    with open(os.path.join(folder, job.recipe), encoding="utf-8") as f:
        text = f.read()
    own = {}
    for rel in _own_files(text):
        with open(os.path.join(folder, os.path.dirname(job.recipe), rel), "rb") as f:
            own[rel] = f.read()
    return {"name": job.name, "recipe": text, "files": own, "nir": job.nir is not None,
            "fingerprint": client_fingerprint}


def _own_files(recipe_text: str) -> List[str]:
    """The `file:` textures of an item's layers, relative to its folder (catalog.ITEM_FILES/...)."""
    if "file:" not in recipe_text:          # nearly every item: no need to parse it
        return []
    import yaml

    data = yaml.load(recipe_text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    out = []
    for layer in (data.get("layers") if isinstance(data, dict) else None) or []:
        if not isinstance(layer, dict):
            continue
        for comp in [layer.get("component")] + list(layer.get("components") or []):
            rel = comp.get("file") if isinstance(comp, dict) else None
            if isinstance(rel, str) and rel not in out:
                norm = os.path.normpath(rel)
                if os.path.isabs(norm) or norm.startswith(".."):
                    raise UserError(f"the item recipe names {rel!r}, outside its folder: a worker cannot have it")
                out.append(norm)
    return out


_worker_lock = threading.Lock()
_worker_state: Dict[str, object] = {}


def _worker_name() -> str:
    try:
        from distributed import get_worker

        address = get_worker().address
    except (ImportError, ValueError):
        address = "(not in a Dask worker)"
    return f"{address} (host {socket.gethostname()})"


def _worker_ready(client_fingerprint: Dict[str, str]) -> Optional[str]:
    """Once per worker process: the same fingerprint as the client's, povray, the texture library
    (generated here once, before the first render, rather than by every render at once).
    None, or what is wrong with this worker."""
    with _worker_lock:
        if "fingerprint" not in _worker_state:
            _worker_state["fingerprint"] = fingerprint()
        differs = mismatch(_worker_state["fingerprint"], client_fingerprint)
        if differs:
            return "; ".join(differs)
        if "library" not in _worker_state:
            from iriscompile.compiler.povray import POVRAY
            from iriscompile.catalog.runner import ensure_library

            if shutil.which(POVRAY) is None:
                return f"povray ({POVRAY}) is not installed there"
            try:
                ensure_library()
            except (UserError, OSError) as e:
                return f"its texture library cannot be made: {e}"
            _worker_state["library"] = True
    return None


def _portable(path: str, roots: List[Tuple[str, str]]) -> List[str]:
    """An absolute path as [root name, path inside it], or ["", path] if under no known root."""
    for name, root in roots:
        if path.startswith(root + os.sep):
            return [name, path[len(root) + 1:]]
    return ["", path]


def _roots(catalog_folder: str) -> List[Tuple[str, str]]:
    """The folders a dependency file names (store.record's sources), the longest first, since
    one may lie inside another (a checkout holds the package, the templates and the manifest)."""
    from iriscompile.files.places import manifest_path, templates_dir

    package = str(Path(__file__).resolve().parents[1])
    roots = [("catalog", os.path.realpath(catalog_folder)), ("package", package),
             ("templates", str(templates_dir())), ("manifest", str(manifest_path().parent)),
             ("textures", _texture_folder())]
    return sorted(roots, key=lambda r: -len(r[1]))


def render_item(task: dict) -> dict:
    """One item: `render_items([task])`'s one result."""
    return render_items([task])[0]


def render_items(tasks: List[dict]) -> List[dict]:
    """Run on a worker: render a batch of items (item_task each) in one private folder, in one
    process and the fewest povray runs (runner.run_batch, exactly what the local build runs), and
    return each item's files' bytes, in the order of `tasks`.

    Each result is {"status": "ok", "outputs": [bytes per job output], "deps": [portable paths per
    step], "clean", "worker", "seconds"}, or {"status": "failed", "message"} for an item that cannot
    be made (not retried: it would fail again), or {"status": "mismatch", "message"} for a worker
    that must not render for this client."""
    from iriscompile.catalog.jobs import make_job
    from iriscompile.catalog.runner import run_batch

    start = time.monotonic()
    problem = _worker_ready(tasks[0]["fingerprint"])
    if problem:
        return [{"status": "mismatch", "message": f"worker {_worker_name()} cannot render for this client: {problem}"}
                for _ in tasks]
    jobs = [make_job(t["name"], t["nir"]) for t in tasks]
    work = os.path.realpath(tempfile.mkdtemp(prefix=f"iriscompile-{tasks[0]['name']}-"))
    try:
        for task, job in zip(tasks, jobs):
            for sub in {os.path.dirname(p) for p in (job.recipe, job.sidecar, job.image, job.nir, job.steps[0].deps)
                        if p}:
                os.makedirs(os.path.join(work, sub), exist_ok=True)
            with open(os.path.join(work, job.recipe), "w", encoding="utf-8") as f:
                f.write(task["recipe"])
            for rel, data in task.get("files", {}).items():
                path = os.path.join(work, os.path.dirname(job.recipe), rel)
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "wb") as f:
                    f.write(data)
        errors: Dict[str, Optional[str]] = {}
        try:
            run_batch(jobs, work, lambda job, error: errors.__setitem__(job.name, error), timeout=STEP_TIMEOUT)
        except (UserError, RecipeError, OSError) as e:
            errors = {j.name: str(e) for j in jobs}
        except Exception as e:  # e.g. a failure to start the process: the items, not the worker
            errors = {j.name: f"{type(e).__name__}: {e}" for j in jobs}
        roots = _roots(work)
        results = []
        for job in jobs:
            error = errors.get(job.name)
            if error is not None:
                results.append({"status": "failed", "message": f"{error} (on worker {_worker_name()})"})
                continue
            outputs = []
            for rel in job.outputs:
                with open(os.path.join(work, rel), "rb") as f:
                    outputs.append(f.read())
            # an item with `sensor:` faults also made its clean renders (clean/images, clean/nir)
            clean = {}
            for rel in (job.clean_image, job.clean_nir):
                if os.path.isfile(os.path.join(work, rel)):
                    with open(os.path.join(work, rel), "rb") as f:
                        clean[rel] = f.read()
            deps = [[_portable(p, roots) for p in read_deps(os.path.join(work, s.deps))] for s in job.steps]
            results.append({"status": "ok", "outputs": outputs, "deps": deps, "clean": clean,
                            "worker": _worker_name(), "seconds": round(time.monotonic() - start, 3)})
        return results
    finally:
        shutil.rmtree(work, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# The client: connecting, submitting with a window, writing what comes back


def _dask():
    try:
        import distributed
    except ImportError:
        raise UserError("a cluster build needs Dask distributed, which is not installed",
                        "pip install 'iriscompile[cluster]'") from None
    # Dask reports a lost connection by logging tracebacks; the build reports it in one line itself.
    # (Its logging configuration gives some loggers levels of their own: quieten each of them.) So
    # does tornado, its event loop, for a callback that fails while a Ctrl-C cancels the tasks
    # (distributed's own cancel raised NameError there under load: "Exception in callback").
    names = [n for n in logging.root.manager.loggerDict if n.startswith(("distributed.", "tornado."))]
    for name in ["distributed", "tornado"] + names:
        logging.getLogger(name).setLevel(logging.CRITICAL)
    return distributed


SCHEMES = ("tcp", "tls")     # the transports a build uses (ucx, inproc, ws need what a node may not have)
MAX_ADDRESS = 300            # characters
MAX_SCHEDULER_FILE = 64 * 1024   # bytes: Dask's file is a few hundred


def check_address(address: str) -> str:
    """A scheduler address as typed (--scheduler, or the scheduler file's): non-empty, printable,
    short, tcp:// or tls:// (or HOST:PORT, which Dask reads as tcp). Syntax only, no Dask: a
    usage error before anything starts."""
    shown = address if len(address) <= 60 else address[:57] + "..."
    if not address.strip():
        raise ValueError("the scheduler address is empty (e.g. tcp://10.0.0.5:8786)")
    if len(address) > MAX_ADDRESS or not address.isprintable() or address != address.strip():
        raise ValueError(f"{ascii(shown)} is not a Dask scheduler address (e.g. tcp://10.0.0.5:8786)")
    scheme = address.split("://", 1)[0].lower() if "://" in address else "tcp"
    if scheme not in SCHEMES:
        raise ValueError(f"'{shown}': the {scheme}:// transport is not supported here; "
                         f"use {' or '.join(s + '://' for s in SCHEMES)}")
    return address


def scheduler_address(scheduler_file: str) -> str:
    """The address in a scheduler file (`dask scheduler --scheduler-file FILE` writes it): a
    regular file of at most 64 kB (a FIFO or /dev/zero is refused without reading), JSON of
    bounded depth."""
    import stat

    try:
        fd = os.open(scheduler_file, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as f:
            st = os.fstat(f.fileno())
            if not stat.S_ISREG(st.st_mode):
                raise UserError(f"the scheduler file {scheduler_file} is not a regular file (a FIFO or a device?)")
            raw = f.read(MAX_SCHEDULER_FILE + 1)
    except OSError as e:
        raise UserError(f"cannot read the scheduler file {scheduler_file}: {e.strerror}",
                        "start the scheduler with `dask scheduler --scheduler-file FILE` first") from None
    if len(raw) > MAX_SCHEDULER_FILE:
        raise UserError(f"{scheduler_file} is not a Dask scheduler file (larger than {MAX_SCHEDULER_FILE // 1024} kB)")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (ValueError, RecursionError):    # RecursionError: [[[[...]]]] nested thousands deep
        raise UserError(f"{scheduler_file} is not a Dask scheduler file (not JSON)") from None
    address = data.get("address") if isinstance(data, dict) else None
    if not isinstance(address, str) or not address:
        raise UserError(f"{scheduler_file} is not a Dask scheduler file (no 'address')")
    try:
        return check_address(address)
    except ValueError as e:
        raise UserError(f"{scheduler_file}: {e}") from None


def connect(address: Optional[str] = None, scheduler_file: Optional[str] = None,
            timeout: float = CONNECT_TIMEOUT):
    """A distributed.Client, or a UserError within `timeout` seconds saying why not."""
    if scheduler_file:
        address = scheduler_address(scheduler_file)
    try:
        check_address(address)
    except ValueError as e:
        raise UserError(str(e)) from None
    distributed = _dask()
    address = _checked_address(distributed, address)
    try:
        _probe(distributed, address, timeout)
    except (OSError, asyncio.TimeoutError, TimeoutError) as e:
        raise UserError(f"cannot reach the Dask scheduler at {address} within {timeout:g} s ({_why(e)})",
                        "is `dask scheduler` running there, and is the address right (e.g. tcp://HOST:8786)?") from None
    except Exception as e:  # whatever answers there is not a Dask scheduler
        raise UserError(f"{address} does not answer as a Dask scheduler ({type(e).__name__}: {_why(e)})",
                        "is the address right (e.g. tcp://HOST:8786)?") from None
    try:
        return distributed.Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as e:
        raise UserError(f"cannot connect to the Dask scheduler at {address} ({_why(e)})") from None


def _checked_address(distributed, address: str) -> str:
    """Dask's own parsing, before any connection: a bad address is a message, not a hang."""
    from distributed.comm import parse_address, resolve_address

    try:
        scheme, location = parse_address(address)
        if scheme in ("tcp", "tls"):
            from distributed.comm.addressing import parse_host_port
            parse_host_port(location)
        return resolve_address(address)
    except (ValueError, TypeError) as e:
        raise UserError(f"'{address}' is not a Dask scheduler address: {_why(e)}", "e.g. tcp://10.0.0.5:8786") from None
    except OSError as e:  # the host name does not resolve
        raise UserError(f"cannot reach the Dask scheduler at {address}: {_why(e)}") from None


def _probe(distributed, address: str, timeout: float) -> None:
    """Ask the scheduler who it is, in a loop of our own. A failed distributed.Client would
    otherwise spend another 10 s closing itself on the way out."""
    from distributed.core import rpc

    async def identity():
        r = rpc(address, timeout=timeout)
        try:
            return await r.identity()
        finally:
            await r.close_rpc()

    async def bounded():
        return await asyncio.wait_for(identity(), timeout)

    asyncio.run(bounded())


def _why(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return text[0][:200] if text else type(e).__name__


def describe(client) -> str:
    """One line for the user: where, how many workers and threads, the dashboard."""
    threads = client.nthreads()          # worker address -> its threads
    return (f"Dask scheduler {client.scheduler.address}: {len(threads)} workers, {sum(threads.values())} threads; "
            f"dashboard {client.dashboard_link}")


def _write_bytes(path: str, data: bytes) -> None:
    """Beside the target, verified, then renamed: a reader never sees half a file (store)."""
    from iriscompile.files.store import write_bytes

    write_bytes(path, data)


def write_result(job, folder: str, result: dict) -> None:
    """The worker's bytes into the catalog folder, under the job's own names (never a name the
    worker chose), the dependency files with this machine's paths, the sidecar last."""
    from iriscompile.files.deps import write_dep_file

    outputs = result["outputs"]
    if len(outputs) != len(job.outputs) or len(result["deps"]) != len(job.steps):
        raise UserError(f"{job.name}: the worker sent {len(outputs)} files for {len(job.outputs)} outputs")
    roots = dict(_roots(folder))
    for rel, data in zip(job.outputs, outputs):
        if rel != job.sidecar:
            _write_bytes(os.path.join(folder, rel), data)
    clean = result.get("clean") or {}
    for rel in (job.clean_image, job.clean_nir):          # the job's own names only, whatever was sent
        if rel in clean:
            os.makedirs(os.path.dirname(os.path.join(folder, rel)), exist_ok=True)
            _write_bytes(os.path.join(folder, rel), clean[rel])
    for step, portable in zip(job.steps, result["deps"]):
        files = [os.path.join(roots[name], p) if name in roots else p for name, p in portable]
        target = step.argv[step.argv.index("-o") + 1]
        write_dep_file(os.path.join(folder, step.deps), target, files or [os.path.join(roots["catalog"], job.recipe)])
    _write_bytes(os.path.join(folder, job.sidecar), outputs[job.outputs.index(job.sidecar)])


class DaskRunner(Runner):
    """Batches of jobs (at most `batch` items each, runner.batches) as Dask tasks, at most `window`
    tasks in flight (default TASKS_PER_THREAD per worker thread, followed as workers come and
    go); results written as they complete, then released. `task(list of item_task)` returns one
    result per item (render_items)."""

    def __init__(self, client, window: Optional[int] = None, task=render_items, batch: int = BATCH):
        self.client = client
        self.fixed_window = window
        self.task = task
        self.batch = max(1, batch)
        self._threads = (0.0, 0)         # (when asked, worker threads)
        self._running = (0.0, 0)
        self._keys: Dict[str, int] = {}  # our tasks' keys -> their items

    def window(self) -> int:
        if self.fixed_window:
            return self.fixed_window
        now = time.monotonic()
        if now - self._threads[0] > 2:
            try:
                self._threads = (now, sum(self.client.nthreads().values()))
            except (OSError, TimeoutError):     # distributed's CommClosedError is an OSError
                raise self._lost() from None
        return max(2, TASKS_PER_THREAD * self._threads[1])

    def running(self) -> int:
        """Items of our tasks a worker is processing now (asked of the scheduler at most once a second)."""
        now = time.monotonic()
        if now - self._running[0] > 1:
            try:
                busy = sum(self._keys.get(k, 0) for keys in self.client.processing().values() for k in keys)
            except Exception:  # a progress line is not worth failing the build for (_next notices a loss)
                busy = self._running[1]
            self._running = (now, busy)
        return self._running[1]

    def run(self, jobs: Iterator, folder: str, finished: Finished) -> None:
        import queue

        _dask()
        client_fp = fingerprint()
        build_id = uuid.uuid4().hex[:8]
        in_flight: Dict[object, List] = {}        # future -> its batch of jobs
        ended: "queue.Queue" = queue.Queue()      # futures as they finish, err or are cancelled
        next_batch = batches(jobs, self.batch, self.window())

        def fill() -> None:
            while len(in_flight) < self.window():
                batch = next_batch()
                if not batch:
                    return
                key = f"{batch[0].name}-{len(batch)}-{build_id}"
                fut = self.client.submit(self.task, [item_task(job, folder, client_fp) for job in batch], key=key,
                                         pure=False, retries=RETRIES)
                self._keys[key] = len(batch)
                in_flight[fut] = batch
                fut.add_done_callback(ended.put)

        try:
            fill()
            while in_flight:
                fut = self._next(ended)
                batch = in_flight.pop(fut)
                self._keys.pop(fut.key, None)
                errors = self._settle(fut, batch, folder)
                fut.release()            # the scheduler and the worker forget the result
                del fut
                for job, error in zip(batch, errors):
                    finished(job, error)
                fill()
        except BaseException:
            self._cancel(list(in_flight))
            raise

    def _next(self, ended):
        """The next future to finish; a ClusterLost if the scheduler went away meanwhile."""
        import queue

        while True:
            try:
                return ended.get(timeout=0.5)
            except queue.Empty:
                if self.client.status not in ("running", "connecting"):
                    raise self._lost() from None

    def _lost(self) -> ClusterLost:
        return ClusterLost(f"lost the Dask scheduler at {self.client.scheduler.address} mid-build",
                           "what was written is kept; run the same command again to resume "
                           "(on the cluster, or without --scheduler to finish here)")

    def _settle(self, fut, batch: List, folder: str) -> List[Optional[str]]:
        """Write a finished task's files; each item's error message, or None. Raises for the build."""
        if fut.status == "cancelled":
            raise self._lost()
        if fut.status == "error":
            exc = fut.exception()
            name = type(exc).__name__
            if name == "KilledWorker":
                return [(f"the workers running it died {exc.args[1] if len(exc.args) > 1 else 'several'} "
                         f"times over (KilledWorker): does it need more memory than a worker has?")] * len(batch)
            if isinstance(exc, (ImportError, AttributeError)):
                raise UserError(f"a worker cannot run iriscompile's tasks: {name}: {exc}",
                                "install the same iriscompile (pip install 'iriscompile[cluster]') on every worker")
            return [f"{name}: {exc}"] * len(batch)
        try:
            results = fut.result()
        except Exception as e:  # lost between finishing and fetching: counted as these items' failure
            if self.client.status not in ("running", "connecting"):
                raise self._lost() from None
            return [f"{type(e).__name__}: {e}"] * len(batch)
        if not isinstance(results, list) or len(results) != len(batch):
            return [f"the worker sent {len(results) if isinstance(results, list) else 'no'} results "
                    f"for {len(batch)} items"] * len(batch)
        errors: List[Optional[str]] = []
        for job, result in zip(batch, results):
            if result["status"] == "mismatch":
                raise UserError(result["message"], "install the same iriscompile version (and templates and texture "
                                                   "manifest) on the client and on every worker")
            if result["status"] == "failed":
                errors.append(result["message"])
                continue
            write_result(job, folder, result)
            errors.append(None)
        return errors

    def _cancel(self, futures: list) -> None:
        if not futures or self.client.status != "running":
            return
        try:
            self.client.cancel(futures, force=True)
        except Exception:  # cancelling is best effort: the scheduler may be gone already
            pass
