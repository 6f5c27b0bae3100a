"""Running POV-Ray 3.7: the argument list (a pure function, so tests can check it), progress,
its error messages in a few clear lines, and atomic output.
"""
from __future__ import annotations

import os
import re
import select
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Callable, List, Optional, Sequence, Tuple

from iriscompile import children
from iriscompile.diagnostics import UserError

POVRAY = os.environ.get("IRISCOMPILE_POVRAY", "povray")
DEFAULT_TIMEOUT_S = 3600


class PovrayFailed(UserError):
    """povray's own error; `frame` the animation frame it was rendering (1-based), if it was one."""

    def __init__(self, message: str, hint: str = "", frame: Optional[int] = None):
        super().__init__(message, hint)
        self.frame = frame


@dataclass(frozen=True)
class RenderJob:
    scene_file: str            # the .pov, absolute
    output_file: str           # where povray writes (a temporary name beside the final one)
    width: int
    height: int
    antialias: float           # 0 = off
    search_path: Sequence[str]
    threads: int = 0           # 0 = povray's default (all cores)
    alpha: bool = False
    bits: int = 8
    frames: int = 1            # > 1: an animation of that many frames, frame_number 1..n (frame_files)


def frame_files(job: RenderJob) -> List[str]:
    """The files povray writes: `output_file` for one frame; for an animation the frame number
    appended to its base name, zero-padded to the width of the last one (POV-Ray's
    ImageProcessing::GetOutputFilename), so frame.png becomes frame1.png ... frame4.png."""
    if job.frames == 1:
        return [job.output_file]
    base, ext = os.path.splitext(job.output_file)
    if base[-1:].isdigit():        # povray would append to the digit: frame2 + 1 = frame21
        raise ValueError(f"an animation's output name must not end in a digit: {job.output_file}")
    width = len(str(job.frames))
    return [f"{base}{k:0{width}d}{ext}" for k in range(1, job.frames + 1)]


def povray_args(job: RenderJob) -> List[str]:
    """The povray command line. -D: Debian's povray.ini turns the display on. Output is sRGB PNG."""
    args = [POVRAY, "-D", "-V", "-GR", "-GD",
            f"+I{_path(job.scene_file)}", f"+O{_path(job.output_file)}", "+FN" + ("16" if job.bits == 16 else ""),
            f"+W{job.width}", f"+H{job.height}", "File_Gamma=sRGB", "-P"]
    if job.antialias > 0:
        # +AM2 adaptive, no jitter: jitter is not reproducible between runs.
        args += [f"+A{job.antialias:.2f}", "+AM2", "-J"]
    else:
        args += ["-A"]
    if job.alpha:
        args += ["+UA"]
    if job.threads:
        args += [f"+WT{job.threads}"]
    if job.frames > 1:
        # one process renders every frame, re-parsing the scene for each: POV-Ray's start-up and
        # message-loop waits (~0.65 s) are paid once, not once per pass
        args += ["+KFI1", f"+KFF{job.frames}"]
    for p in job.search_path:
        args.append(f"+L{_path(p)}")
    return args


_PLAIN_PATH = re.compile(r"^[A-Za-z0-9._/+,@~=-]+$")


def _path(path: str) -> str:
    """A file name as povray's option parser takes it: as it is, or in double quotes when it has
    a space or another character povray would split on (a folder named 'my eyes'). A double quote
    cannot be written inside one, so a name with one is refused."""
    if _PLAIN_PATH.match(path):
        return path
    if '"' in path or "\n" in path:
        raise UserError(f"povray cannot be given the file name {path!r}", "rename the folder")
    return f'"{path}"'


_ERROR_LINE = re.compile(r"^File '([^']*)' line (\d+): (.*)$")


# povray names a file by the path it was given: the generated scene's is a private temporary
# folder, which a message must not name (the user gave no such file)
_FILE_PATH = re.compile(r"File '(?:[^'\n]*/)?([^'/\n]+)'")


def summarise_error(stderr: str) -> str:
    """povray's message without its banner: the 'File ... line N: Parse Error: ...' part, unwrapped,
    each file by its name alone (scene.pov: the generated scene; iriscompile.inc: the templates)."""
    lines = [_FILE_PATH.sub(r"File '\1'", ln.rstrip()) for ln in stderr.splitlines()]
    keep: List[str] = []
    for i, ln in enumerate(lines):
        if "Parse Error" in ln or "Fatal" in ln or ln.startswith("File '") or "Possible Parse Error" in ln \
                or "Error" in ln and "Render failed" not in ln and "povray.conf" not in ln:
            keep.append(ln.strip())
            # povray wraps long messages at ~80 columns: keep the continuation lines too
            for cont in lines[i + 1:i + 3]:
                if cont.strip() and not cont.startswith(("File", "Render", "-")) and cont[:1] != "=":
                    keep.append(cont.strip())
    if not keep:
        keep = [ln.strip() for ln in lines if ln.strip() and "povray.conf" not in ln][-4:]
    seen, out = set(), []
    for k in keep:
        if k not in seen:
            seen.add(k)
            out.append(k)
    return "\n".join(out[:6])


_SCENE_IMAGE = re.compile(r'"([^"\n]+\.png)"')


def check_scene_images(job: RenderJob) -> None:
    """Every PNG the scene names, found on its library path and checked (imagefiles) before
    povray runs: povray's own message for a bad image points at the template's image_pattern
    line and never names the file."""
    from iriscompile.files.imagefiles import ImageProblem, probe_png

    try:
        with open(job.scene_file, encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError:
        return
    names = set(_SCENE_IMAGE.findall(text))
    for name in sorted(names):
        candidates = [name] if os.path.isabs(name) else [os.path.join(d, name) for d in job.search_path]
        path = next((c for c in candidates if os.path.isfile(c)), None)
        if path is None:
            raise UserError(f"the scene needs the image {name}, which is in none of: {', '.join(job.search_path)}")
        try:
            probe_png(path)
        except ImageProblem as e:
            raise UserError(f"the texture {path} {e}", "povray cannot read it; restore or regenerate it") from None


def check_povray() -> str:
    exe = shutil.which(POVRAY)
    if exe is None:
        if "IRISCOMPILE_POVRAY" in os.environ:
            raise UserError(f"povray was not found: IRISCOMPILE_POVRAY={POVRAY} is not an executable program",
                            "unset IRISCOMPILE_POVRAY to use `povray` from PATH")
        raise UserError("povray was not found on PATH",
                        "install it with `apt-get install povray` (or run `make`, which does)")
    return exe


_PROGRESS = re.compile(rb"Rendered (\d+) of (\d+) pixels")


def run(job: RenderJob, *, progress: Optional[Callable[[int, int], None]] = None,
        timeout: float = DEFAULT_TIMEOUT_S, cwd: Optional[str] = None) -> str:
    """Run povray; returns its stderr text. Raises UserError with povray's own message on failure.
    On Ctrl-C or a timeout povray's whole process group is killed and nothing is left behind."""
    check_povray()
    check_scene_images(job)
    args = povray_args(job)
    if progress is not None:
        args = [a for a in args if a != "-V"] + ["+V"]
    proc = subprocess.Popen(args, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, start_new_session=True, preexec_fn=_die_with_parent)
    # a signal to iriscompile kills it even when a worker thread started it (children.stop_all)
    children.register(proc, own_group=True)
    err = bytearray()
    start = time.monotonic()
    try:
        fd = proc.stderr.fileno()
        while True:
            left = timeout - (time.monotonic() - start)
            if left <= 0:
                _kill(proc)
                raise _stopped(timeout)
            # a blocking wait for povray's next message (or its exit, which ends the pipe): a
            # fixed sleep between polls would add its length to every run
            ready, _, _ = select.select([fd], [], [], min(left, 1.0))
            if not ready:
                continue
            chunk = os.read(fd, 65536)
            if not chunk:
                break
            err += chunk
            if progress is not None:
                found = _PROGRESS.findall(bytes(err[-400:]))
                if found:
                    done, total = found[-1]
                    progress(int(done), int(total))
        try:
            proc.wait(timeout=max(0.0, timeout - (time.monotonic() - start)))
        except subprocess.TimeoutExpired:
            _kill(proc)
            raise _stopped(timeout) from None
        rc = proc.wait()
    except BaseException:
        _kill(proc)
        raise
    finally:
        children.unregister(proc)
    text = err.decode("utf-8", "replace")
    if rc != 0 and 0 < rc < 128 and not text.strip():
        raise UserError(f"povray ({POVRAY}) failed with exit status {rc} and printed nothing",
                        "is IRISCOMPILE_POVRAY a POV-Ray 3.7? `povray --version` should name it")
    if rc != 0:
        if rc < 0 or rc >= 128:
            sig = -rc if rc < 0 else rc - 128
            name = signal.Signals(sig).name if sig in signal.Signals._value2member_map_ else str(sig)
            raise UserError(f"povray stopped abnormally ({name})\n{summarise_error(text)}",
                            "this is a povray crash; please report the recipe")
        raise PovrayFailed(f"povray failed:\n{summarise_error(text)}",
                           frame=failed_frame(text) if job.frames > 1 else None)
    return text


def _stopped(timeout: float) -> UserError:
    return UserError(f"povray took longer than {timeout:.0f} s and was stopped",
                     "render smaller (--width/--height) or with --quality preview")


_FRAME = re.compile(r"Rendering frame (\d+) of (\d+)")


def failed_frame(stderr: str) -> Optional[int]:
    """The frame an animation was rendering when it failed (1-based), from povray's own lines."""
    found = _FRAME.findall(stderr)
    return int(found[-1][0]) if found else None


_TRACE = re.compile(r"Trace Time:.*?\(([\d.]+) seconds\)\s*using \d+ thread\(s\) with ([\d.]+) CPU-seconds")


def trace_seconds(stderr: str) -> Tuple[float, float]:
    """Wall and CPU seconds povray says it spent tracing rays (its render statistics, summed over
    the frames of an animation): the work itself, without start-up, parsing or waiting."""
    found = _TRACE.findall(stderr)
    return sum(float(w) for w, _ in found), sum(float(c) for _, c in found)


def _die_with_parent() -> None:
    """In the child, before exec: if iriscompile itself is killed (SIGKILL cannot be caught, so
    `_kill` never runs), Linux sends povray SIGKILL too, rather than leaving it rendering for hours
    in its own session. Elsewhere this does nothing."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def _kill(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


class TerminalProgress:
    """A one-line progress meter on a terminal (`\r` redraws it). `end()` finishes the line, so
    whatever is printed next (the "wrote" line, an error) starts on a line of its own: povray's
    last report is often short of the last pixel, so 100% cannot be waited for."""

    def __init__(self, label: str):
        self.label = label
        self.last = -1

    def __call__(self, done: int, total: int) -> None:
        pct = int(100 * done / max(total, 1))
        if pct != self.last:
            self.last = pct
            sys.stderr.write(f"\r{self.label}: {pct:3d}% ({done}/{total} px)")
            sys.stderr.flush()

    def end(self) -> None:
        if self.last >= 0:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self.last = -1


def terminal_progress(label: str) -> Optional[TerminalProgress]:
    """The progress meter on a terminal; nothing when stderr is a file or pipe."""
    return TerminalProgress(label) if sys.stderr.isatty() else None
