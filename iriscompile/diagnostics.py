"""Diagnostics: every problem found in a recipe, and the one function that formats them.

Like `tomllib`, every message carries a position; unlike a parser that stops at the first
problem, validation collects all of them so a user fixes a recipe in one pass.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Optional

from .model import Pos


@dataclass(frozen=True)
class Diagnostic:
    pos: Optional[Pos]
    message: str
    hint: str = ""
    severity: str = "error"


def format_diagnostic(d: Diagnostic) -> str:
    """`path:line:col: error: message (hint)` - the shape compilers and editors understand."""
    where = str(d.pos) if d.pos else "<recipe>"
    text = f"{where}: {d.severity}: {d.message}"
    if d.hint:
        text += f" ({d.hint})"
    return text


class RecipeError(Exception):
    """Raised with every diagnostic found; the CLI prints them and exits 1."""

    def __init__(self, diagnostics: Iterable[Diagnostic]):
        self.diagnostics = tuple(diagnostics)
        super().__init__("\n".join(format_diagnostic(d) for d in self.diagnostics))


class UserError(Exception):
    """A problem with the environment or the command line (missing povray, unwritable folder):
    printed as one clear `error:` line, never a traceback."""

    def __init__(self, message: str, hint: str = ""):
        self.message = message
        self.hint = hint
        super().__init__(message + (f" ({hint})" if hint else ""))


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    import difflib

    close = difflib.get_close_matches(str(word), sorted(set(choices)), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else ""
