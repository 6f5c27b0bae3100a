"""iriscompile: an ocularist's layered iris recipe (YAML) -> POV-Ray scene -> render -> golden check."""

__version__ = "0.1.0"
