"""Catalogs on Dask (issue 13): throughput here, on one worker and on two, and the client's memory
for a 100,000-item catalog.

    python bench/cluster_bench.py [--seeds 4] [--size 192] [--quality preview] [--big 100000] [--no-big]

Throughput: the three bundled paper recipes x N seeds, built from scratch six ways (MODES), each
with an empty cache (seeded textures are made afresh, as in a real build) and the same texture
library: the local build with 1, 2 and 6 jobs, and the cluster build on a scheduler with 1 and 2
`dask worker --nthreads 1` processes and with 2 of `--nthreads 3`, all on 127.0.0.1. Only `build`
is timed (not expansion, not starting the cluster). Per-task overhead compares one worker with one
local job (the same povray runs, one at a time); scaling efficiency is two workers against twice
one worker; three items per core against one is what the idle povray runs leave room for.

Memory: the client (this process) expands a catalog of `--big` items into a folder (the real
`expand`, files written), then submits every item through the real DaskRunner to a scheduler with
two workers whose task renders nothing (it answers at once), so the figure is the client's own
cost of the expansion, the futures, the window and the bookkeeping. Peak RSS is from getrusage;
RSS is also sampled every 10,000 items to show it stays flat.

`run(report)` appends markdown lines to `report` for bench/run.py; `main()` prints them.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
DASK = str(Path(sys.executable).parent / "dask")
IDLE_SECONDS = 10
# local-N: `catalog build --jobs N`; cluster-N[xT]: N `dask worker --nthreads T` (T 1 unless given).
# Each cluster run right after its local twin, so that the two see much the same load.
MODES = ("local-1", "cluster-1", "local-2", "cluster-2", "local-6", "cluster-2x3")


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class LocalCluster:
    """`dask scheduler` and N `dask worker --nthreads T` processes on 127.0.0.1, random ports."""

    def __init__(self, folder: Path, workers: int, env: dict, threads: int = 1):
        self.folder, self.env = folder, env
        folder.mkdir(parents=True, exist_ok=True)
        sched_file = folder / "scheduler.json"
        log = open(folder / "cluster.log", "w")
        self.procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                        "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(sched_file)],
                                       env=env, stdout=subprocess.DEVNULL, stderr=log)]
        deadline = time.monotonic() + 60
        while not sched_file.exists():
            if time.monotonic() > deadline:
                raise RuntimeError("the scheduler did not start")
            time.sleep(0.1)
        self.address = json.loads(sched_file.read_text())["address"]
        for k in range(workers):
            self.procs.append(subprocess.Popen(
                [DASK, "worker", self.address, "--nthreads", str(threads), "--no-nanny", "--host", "127.0.0.1",
                 "--dashboard-address", "127.0.0.1:0", "--local-directory", str(folder / f"w{k}")],
                env=env, stdout=subprocess.DEVNULL, stderr=log))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def cpu_here() -> float:
    """CPU seconds of this process and of every child it has waited for (and theirs: povray)."""
    return sum(getattr(resource.getrusage(who), f) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
               for f in ("ru_utime", "ru_stime"))


def cpu_of(pids: List[int]) -> float:
    """CPU seconds of other processes (the scheduler, the workers) and of the children they waited for."""
    import psutil

    total = 0.0
    for pid in pids:
        t = psutil.Process(pid).cpu_times()
        total += t.user + t.system + t.children_user + t.children_system
    return total


def _catalog(folder: Path, seeds: int, size: int, quality: str) -> Path:
    p = folder / "bench.yaml"
    p.write_text(
        "catalog: 1\nname: bench\n"
        f"recipes: [{ROOT}/recipes/brown-12.yaml, {ROOT}/recipes/green-30.yaml, {ROOT}/recipes/blue-50.yaml]\n"
        f"axes: {{seed: [{', '.join(str(100 + k) for k in range(seeds))}]}}\n"
        f"render: {{width: {size}, height: {size}, quality: {quality}}}\n")
    return p


def _with_env(env: dict):
    """os.environ set to env for the client in this process (returns a function to restore it)."""
    old = dict(os.environ)
    os.environ.clear()
    os.environ.update(env)

    def restore():
        os.environ.clear()
        os.environ.update(old)
    return restore


def throughput(seeds: int = 4, size: int = 192, quality: str = "preview") -> Dict:
    from iriscompile.catalog.catalogdir import expand
    from iriscompile.catalog.cluster import DaskRunner, connect
    from iriscompile.catalog.runner import LocalRunner, build, ensure_library

    tmp = Path(tempfile.mkdtemp(prefix="cluster-bench-"))
    try:
        library = tmp / "library"
        restore = _with_env(dict(os.environ, IRISCOMPILE_TEXTURES=str(library), IRISCOMPILE_CACHE=str(tmp / "c0")))
        try:
            ensure_library()
        finally:
            restore()
        catalog = _catalog(tmp, seeds, size, quality)
        rows, idle = {}, {}
        for mode in MODES:
            kind, n = mode.split("-")
            n, threads = (n.split("x") + ["1"])[:2]
            env = dict(os.environ, IRISCOMPILE_TEXTURES=str(library), IRISCOMPILE_CACHE=str(tmp / f"cache-{mode}"))
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            out = tmp / f"out-{mode}"
            restore = _with_env(env)
            try:
                ex = expand(str(catalog), str(out))
                print(f"cluster bench: {mode}, {len(ex.jobs)} items ...", file=sys.stderr, flush=True)
                if kind == "local":
                    cpu0 = cpu_here()
                    res = build(ex.jobs, str(out), LocalRunner(int(n)))
                    cpu = cpu_here() - cpu0
                else:
                    with LocalCluster(tmp / f"cluster-{mode}", int(n), env, int(threads)) as c:
                        client = connect(c.address)
                        try:
                            client.wait_for_workers(int(n), timeout=60)
                            pids = [p.pid for p in c.procs]
                            # what the scheduler and workers burn with nothing to do (heartbeats,
                            # monitors), per second: a cost of keeping a cluster, not of a task
                            idle0, t_idle = cpu_of(pids), time.monotonic()
                            time.sleep(IDLE_SECONDS)
                            idle_rate = (cpu_of(pids) - idle0) / (time.monotonic() - t_idle)
                            cpu0 = cpu_here() + cpu_of(pids)
                            res = build(ex.jobs, str(out), DaskRunner(client))
                            cpu = cpu_here() + cpu_of(pids) - cpu0
                            idle[mode] = idle_rate
                        finally:
                            client.close()
            finally:
                restore()
            if res.failed:
                raise RuntimeError("; ".join(res.failed))
            background = idle.get(mode, 0.0) * res.seconds
            rows[mode] = {"items": len(ex.jobs), "seconds": res.seconds,
                          "per_minute": 60 * len(ex.jobs) / res.seconds, "cpu_per_item": cpu / len(ex.jobs),
                          "task_cpu_per_item": (cpu - background) / len(ex.jobs), "idle_rate": idle.get(mode, 0.0),
                          "load": os.getloadavg()[0]}
        t = {m: r["seconds"] for m, r in rows.items()}
        c = {m: r["task_cpu_per_item"] for m, r in rows.items()}
        return {"rows": rows, "size": size, "quality": quality,
                "overhead": t["cluster-1"] / t["local-1"] - 1,
                "cpu_overhead": c["cluster-1"] / c["local-1"] - 1,
                "cpu_overhead_2": c["cluster-2"] / c["local-2"] - 1,
                "all_cpu_overhead": rows["cluster-1"]["cpu_per_item"] / rows["local-1"]["cpu_per_item"] - 1,
                "per_item_overhead_s": (t["cluster-1"] - t["local-1"]) / rows["cluster-1"]["items"],
                "scaling": t["cluster-1"] / (2 * t["cluster-2"]),
                "local_scaling": t["local-1"] / (2 * t["local-2"]),
                "local_oversubscribed": t["local-2"] / t["local-6"],
                "cluster_oversubscribed": t["cluster-2"] / t["cluster-2x3"]}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# Memory for 100,000 items


WINDOW = 64     # tasks in flight in the memory bench: more than the default (2 per worker thread), so the
                # 100,000 answers come faster, and a harder test of the client's memory than the default


def answer_at_once(tasks: list) -> list:
    """The workers' task in the memory bench: no render, an answer at once (as failed items,
    so the client writes nothing: the figure is the client's bookkeeping, not 600,000 files)."""
    return [{"status": "failed", "message": ""} for _ in tasks]


def big_catalog(folder: Path, count: int) -> Path:
    """recipes/catalogs/dataset-1000.yaml with `count` items (random order over every axis)."""
    text = (ROOT / "recipes" / "catalogs" / "dataset-1000.yaml").read_text()
    text = text.replace("count: 1000", f"count: {count}").replace("../", f"{ROOT}/recipes/")
    p = folder / "big.yaml"
    p.write_text(text)
    return p


def memory(count: int = 100_000, folder: Optional[str] = None) -> Dict:
    import cloudpickle

    from iriscompile.catalog.catalogdir import expand
    from iriscompile.catalog.cluster import DaskRunner, connect

    cloudpickle.register_pickle_by_value(sys.modules[__name__])   # the workers need not import bench/
    tmp = Path(tempfile.mkdtemp(prefix="cluster-bench-big-", dir=folder))
    try:
        start_rss = rss_mb()
        t0 = time.monotonic()
        ex = expand(str(big_catalog(tmp, count)), str(tmp / "out"))
        expand_s = time.monotonic() - t0
        after_expand = peak_mb()
        samples: List[float] = []
        seen = [0]

        def finished(job, error):
            seen[0] += 1
            if seen[0] % 10_000 == 0:
                samples.append(round(rss_mb()))

        with LocalCluster(tmp / "cluster", 2, dict(os.environ)) as c:
            client = connect(c.address)
            try:
                client.wait_for_workers(2, timeout=60)
                t0 = time.monotonic()
                DaskRunner(client, window=WINDOW, task=answer_at_once).run(iter(ex.jobs), str(tmp / "out"), finished)
                submit_s = time.monotonic() - t0
            finally:
                client.close()
        return {"items": len(ex.jobs), "start_mb": start_rss, "expand_s": expand_s, "expand_peak_mb": after_expand,
                "submit_s": submit_s, "peak_mb": peak_mb(), "samples": samples, "answered": seen[0], "folder": folder}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def table(t: Optional[Dict], m: Optional[Dict]) -> List[str]:
    lines = []
    if t:
        r = t["rows"]
        lines += [f"The three paper recipes x {r['local-1']['items'] // 3} seeds, {t['size']} px {t['quality']}, "
                  "from an empty cache; `build` alone timed:", "",
                  "| build | items | seconds | items/minute | CPU s per item | less idle Dask CPU | load average after |",
                  "|---|---|---|---|---|---|---|"]
        names = {"local-1": "local, --jobs 1", "local-2": "local, --jobs 2", "cluster-1": "Dask, 1 worker x 1 thread",
                 "cluster-2": "Dask, 2 workers x 1 thread", "local-6": "local, --jobs 6 (the default here)",
                 "cluster-2x3": "Dask, 2 workers x 3 threads"}
        for mode, row in r.items():
            lines.append(f"| {names[mode]} | {row['items']} | {row['seconds']:.1f} | {row['per_minute']:.1f} | "
                         f"{row['cpu_per_item']:.2f} | {row['task_cpu_per_item']:.2f} | {row['load']:.1f} |")
        lines += ["",
                  f"- Per-task overhead in CPU (every process of the build: client, scheduler, workers, "
                  f"their renders; less what the scheduler and workers burn idle, "
                  f"{r['cluster-1']['idle_rate']:.3f} CPU s per s with 1 worker, measured for {IDLE_SECONDS} s "
                  f"before the build), 1 worker against 1 local job: {100 * t['cpu_overhead']:+.1f}%; 2 workers "
                  f"against 2 jobs: {100 * t['cpu_overhead_2']:+.1f}% (goal < 5%). With the idle CPU counted: "
                  f"{100 * t['all_cpu_overhead']:+.1f}%.",
                  f"- The same in wall time, 1 worker against 1 local job: {100 * t['overhead']:+.1f}% "
                  f"({t['per_item_overhead_s']:+.2f} s per item).",
                  f"- Scaling efficiency, 2 workers against 2x one worker: {t['scaling']:.2f} (goal >= 0.9); "
                  f"the local build's, 2 jobs against 2x one: {t['local_scaling']:.2f}.",
                  f"- Three items per core (povray idles in its own loop, bench/catalog_bench.py): the local build "
                  f"with 6 jobs against 2, {t['local_oversubscribed']:.2f}x the items per minute; 2 workers x 3 "
                  f"threads against 2 x 1, {t['cluster_oversubscribed']:.2f}x."]
    if m:
        flat = ", ".join(f"{s}" for s in m["samples"])
        lines += ["", f"Client memory for {m['items']:,} items (recipes/catalogs/dataset-1000.yaml with count "
                  f"{m['items']}): expanding (files written{' to ' + m['folder'] if m.get('folder') else ''}) took {m['expand_s']:.0f} s with a peak RSS of "
                  f"{m['expand_peak_mb']:.0f} MB; then submitting every item to 2 workers whose task answers at "
                  f"once, {WINDOW} in flight, took {m['submit_s']:.0f} s, and the peak RSS of the whole run was {m['peak_mb']:.0f} MB "
                  f"(goal < 500 MB). RSS every 10,000 answers (MB): {flat}."]
    return lines


def run(report: Optional[list] = None, seeds: int = 4, size: int = 192, quality: str = "preview",
        big: Optional[int] = 100_000) -> Dict:
    t = throughput(seeds, size, quality)
    # tmpfs when there is one: the store flushes each of the 100,000 recipes to the disk, an hour on
    # a busy one; tmpfs pages are no more in the process's RSS than the page cache is
    m = memory(big, "/dev/shm" if os.path.isdir("/dev/shm") else None) if big else None
    lines = ["### Catalogs on Dask (bench/cluster_bench.py)", "",
             f"Load average at start: {os.getloadavg()[0]:.2f}.", ""] + table(t, m)
    if report is not None:
        report.extend(lines)
    return {"throughput": t, "memory": m}


def main(argv=None) -> Dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--size", type=int, default=192)
    ap.add_argument("--quality", default="preview", choices=("draft", "preview", "final"))
    ap.add_argument("--big", type=int, default=100_000, help="items of the memory measurement")
    ap.add_argument("--no-big", action="store_true", help="skip the memory measurement")
    ap.add_argument("--only-big", action="store_true", help="only the memory measurement")
    ap.add_argument("--big-dir", help="where the big catalog is expanded (e.g. /dev/shm: the store fsyncs "
                                      "every file, which on a busy disk makes 100,000 items an hour)")
    a = ap.parse_args(argv)
    report: List[str] = []
    if a.only_big:
        m = memory(a.big, a.big_dir)
        report += table(None, m)
        out = {"memory": m}
    else:
        out = run(report, a.seeds, a.size, a.quality, None if a.no_big else a.big)
    print("\n".join(report))
    return out


if __name__ == "__main__":
    main()
