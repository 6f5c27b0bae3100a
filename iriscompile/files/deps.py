"""Make dependency files (`--deps FILE.d`): what a render depends on, so a changed texture or
template re-renders exactly the items that use it. The list is the build's record of its inputs
(store.record), the one `watch` and the bundle read too."""
from __future__ import annotations

import re
from pathlib import Path
from typing import List



_MAKE_SPECIAL = {" ": "\\ ", ":": "\\:", "#": "\\#", "$": "$$", "*": "\\*", "?": "\\?", "[": "\\["}
_MAKE_CANNOT = ("\n", "\t", "\r", ";", "=", "\\")
_MAKE_TABLE = str.maketrans(_MAKE_SPECIAL)     # one C pass per name: a deps file names ~100 files


def make_escape(path: str) -> str:
    """A file name as make reads it in a rule (targets and prerequisites): spaces, ':', '#', '$'
    and wildcards escaped. Names make cannot spell in a rule (';', '=', a backslash, a newline)
    are refused: a dependency file that make misreads is worse than none."""
    from iriscompile.diagnostics import UserError

    bad = [ch for ch in _MAKE_CANNOT if ch in path]
    if bad:
        raise UserError(f"make cannot name {path!r} in a dependency file (it has {bad[0]!r})",
                        "rename the file or its folder")
    return path.translate(_MAKE_TABLE)


def make_unescape(word: str) -> str:
    """The inverse of make_escape, for one word of a rule."""
    out, i = [], 0
    while i < len(word):
        if word[i] == "\\" and i + 1 < len(word):
            out.append(word[i + 1])
            i += 2
        elif word.startswith("$$", i):
            out.append("$")
            i += 2
        else:
            out.append(word[i])
            i += 1
    return "".join(out)


_escape = make_escape


def write_dep_file(deps_file: str, target: str, deps: List[str]) -> None:
    """`target: deps...` as make reads it (also used by a cluster build, whose worker sends the list)."""
    from iriscompile.files.store import write_text

    deps = sorted(deps)
    lines = [f"{_escape(target)}: \\"] + [f"  {_escape(d)} \\" for d in deps[:-1]] + [f"  {_escape(deps[-1])}", ""]
    # Empty rules for each prerequisite: a deleted texture or recipe must not break make.
    lines += [f"{_escape(d)}:" for d in deps] + [""]
    write_text(deps_file, "\n".join(lines))


def read_deps(path: str) -> List[str]:
    """The prerequisites of the first rule of a make dependency file written by deps.write_deps."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError:
        return []
    rule = text.split("\n\n", 1)[0].replace("\\\n", " ")
    parts = re.split(r"(?<!\\):", rule, maxsplit=1)       # the first colon make would read as one
    if len(parts) < 2:
        return []
    return [make_unescape(t) for t in re.split(r"(?<!\\)\s+", parts[1].strip()) if t]
