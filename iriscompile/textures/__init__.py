"""The standard texture library: generated opacity maps and imported scans, used by name.

See library.py for the manifest format, build layout and PNG convention, generators.py for the
geometry convention (the square spans the iris disc; rho = r / R_iris), scan.py for importing
flat-bed scans of painted layers and sheet.py for the contact sheet.
"""

from .library import (
    DEFAULT_MANIFEST,
    DEFAULT_OUT_DIR,
    TextureError,
    TextureSpec,
    find_texture,
    generate_library,
    generate_texture,
    is_up_to_date,
    load_manifest,
    read_opacity_png,
    texture_path,
    write_opacity_png,
)

__all__ = [
    "DEFAULT_MANIFEST",
    "DEFAULT_OUT_DIR",
    "TextureError",
    "TextureSpec",
    "find_texture",
    "generate_library",
    "generate_texture",
    "is_up_to_date",
    "load_manifest",
    "read_opacity_png",
    "texture_path",
    "write_opacity_png",
]
