"""`iriscompile schema`: print the JSON Schema of the recipe language (for editors)."""
from __future__ import annotations

import sys
from pathlib import Path


def configure(p) -> None:
    pass


def run(args) -> int:
    sys.stdout.write((Path(__file__).resolve().parent.parent / "recipe.schema.json").read_text())
    return 0
