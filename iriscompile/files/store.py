"""The one way to write a file, and the rule that inputs are never outputs.

Writing: every file iriscompile produces goes through `write_text`, `write_png`/`PngWriter`,
`write_via` or `publish`. Each writes a temporary file in the target's folder, checks it (a text
file has every byte; a PNG has every chunk, its CRCs, IEND and exactly the pixel data its header
declares), then renames it into place. A full disk or a writer that stops early therefore leaves the
old file, or none, never a truncated one. Before a command writes anything it calls `claim`, which
refuses an output that is one of its inputs (or another of its outputs); the writers refuse a
claimed input too, as a second line. Where files live is places.py's.
"""
from __future__ import annotations

import os
import struct
import tempfile
import zlib
from typing import Callable, Dict, Iterable, Optional, Sequence, Union

from iriscompile.diagnostics import UserError

PathLike = Union[str, os.PathLike]


# ---------------------------------------------------------------------------------------------
# Inputs are never outputs

_claimed_inputs: Dict[tuple, str] = {}


def _identity(path: PathLike) -> Optional[tuple]:
    """(device, inode) of an existing file, so links and other spellings of one file compare equal."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return (st.st_dev, st.st_ino)


def claim(inputs: Iterable[Optional[PathLike]], outputs: Iterable[Optional[PathLike]]) -> None:
    """Refuse, before anything is written, an output that is one of the inputs or names the same
    file as another output; then remember the inputs (all of them: each claim names every input of
    the command running, and replaces the last), so that no writer replaces one."""
    ins = [os.fspath(p) for p in inputs if p]
    outs = [os.fspath(p) for p in outputs if p and os.fspath(p) != "-"]
    known = {}
    for p in ins:
        for k in _file_keys(p):
            known[k] = p
    seen: Dict[object, str] = {}
    for out in outs:
        keys = _file_keys(out)
        for k in keys:
            if k in known:
                raise _is_an_input(out, known[k])
            if k in seen:
                raise UserError(f"{out} and {seen[k]} are the same file: two outputs cannot share it")
        for k in keys:
            seen[k] = out
    # The inputs of the command now running (a process may run several commands: tests, watch)
    _claimed_inputs.clear()
    _claimed_inputs.update(known)


def _file_keys(path: str) -> list:
    """What makes two names one file: the real path, and (when it exists) device and inode."""
    keys = [("path", os.path.realpath(path))]
    ident = _identity(path)
    if ident is not None:
        keys.append(ident)
    return keys


def _is_an_input(path: str, source: str) -> UserError:
    return UserError(f"{path} is an input ({source}): refusing to overwrite it", "write the output somewhere else")


def _refuse_input(path: str) -> None:
    _refuse_special(path)
    for k in _file_keys(path):
        if k in _claimed_inputs:
            raise _is_an_input(path, _claimed_inputs[k])


def _refuse_special(path: str) -> None:
    """An existing target that is not a regular file (a device such as /dev/full, a FIFO, a
    socket, a folder) is never renamed over: as root that would replace /dev/full with a file."""
    import stat

    try:
        mode = os.lstat(path).st_mode
    except (OSError, ValueError):
        return
    if stat.S_ISREG(mode) or stat.S_ISLNK(mode):
        return
    kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a regular file")
    raise UserError(f"{path} is {kind}: refusing to replace it with an output", "write to a file")


_DIGESTS: Dict[tuple, str] = {}


def content_digest(path: PathLike) -> str:
    """SHA-256 of a file's bytes, kept per process while its size and mtime stay: the names of
    derived files (filtered maps, warped maps, composites) hash what their inputs *contain*, so
    the same recipe gives the same names in any checkout, cache or machine."""
    st = os.stat(path)
    key = (os.path.realpath(path), st.st_size, st.st_mtime_ns)
    digest = _DIGESTS.get(key)
    if digest is None:
        import hashlib

        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        digest = _DIGESTS[key] = h.hexdigest()
    return digest


# ---------------------------------------------------------------------------------------------
# Cache entries: verified before use
#
# A derived file (a filtered or warped map, a composite, a seeded or library texture) is named by
# a digest of its inputs, so its name promises its content. The promise is kept by `seal`, which
# (publish(..., seal=True), and the writers' `seal`) records the SHA-256 of the entry's own bytes
# beside it (NAME.sha256) before it appears, and is checked by `cached`
# before every use: an entry replaced by another file (even a valid PNG), a symlink (never
# followed: it could point at a private file a bundle would then copy out), or an entry without
# its record is not used, and its maker writes it again (the same bytes: the name says what they are).

DIGEST_SUFFIX = ".sha256"


def _sha256_nofollow(path: str) -> Optional[str]:
    import hashlib

    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        return None
    with os.fdopen(fd, "rb") as f:
        import stat

        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):
            return None
        # the same memo as content_digest's (this is no link, so its real path is its own): a
        # compile checked each library map here and then hashed it again to name its filtered copy
        key = (os.path.realpath(path), st.st_size, st.st_mtime_ns)
        digest = _DIGESTS.get(key)
        if digest is None:
            h = hashlib.sha256()
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
            digest = _DIGESTS[key] = h.hexdigest()
    return digest


def cached(path: PathLike) -> bool:
    """Whether a cache entry may be used: a regular file (not a link) whose bytes hash to the
    digest `seal` recorded beside it."""
    path = os.fspath(path)
    digest = _sha256_nofollow(path)
    if digest is None:
        return False
    try:
        fd = os.open(path + DIGEST_SUFFIX, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            recorded = f.read(200)
    except OSError:
        return False
    return recorded.strip() == digest.encode("ascii")


def _seal(tmp: str, path: str) -> None:
    """Record the digest of a finished temporary file beside its target, before the rename: the
    entry is valid the moment it appears (another process checking it meanwhile finds it missing,
    or the old one not matching, and makes it too: the same bytes)."""
    digest = _sha256_nofollow(tmp)
    if digest is None:
        raise UserError(f"cannot read back the cache entry {path}")
    # not flushed, as the entry is not (publish): a record lost with it only means making it again
    write_bytes(path + DIGEST_SUFFIX, (digest + "\n").encode("ascii"), durable=False)


# ---------------------------------------------------------------------------------------------
# Verifying a finished file


class Incomplete(Exception):
    """A temporary file is not what its writer meant to write (short, cut off, undecodable)."""


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


def verify_png(path: PathLike, width: Optional[int] = None, height: Optional[int] = None,
               channels: Optional[int] = None) -> None:
    """A complete, decodable PNG: the signature, every chunk whole with a good CRC, IHDR first,
    IEND last, and the IDAT stream inflating to exactly the bytes its header declares (and the size
    and channels the writer meant, when given). Pure Python and zlib: ~10 ms for a 1024 px map."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise Incomplete(f"cannot read it back: {e.strerror}") from None
    if not data.startswith(PNG_SIGNATURE):
        raise Incomplete(f"not a PNG ({len(data)} bytes)")
    pos, header, idat, ended = len(PNG_SIGNATURE), None, zlib.decompressobj(), False
    size = 0
    while pos < len(data):
        if pos + 8 > len(data):
            raise Incomplete("cut off inside a chunk header")
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        end = pos + 12 + length
        if end > len(data):
            raise Incomplete(f"cut off inside its {kind.decode('latin-1')} chunk")
        body = data[pos + 8:pos + 8 + length]
        if zlib.crc32(kind + body) != struct.unpack(">I", data[end - 4:end])[0]:
            raise Incomplete(f"bad CRC in its {kind.decode('latin-1')} chunk")
        if header is None and kind != b"IHDR":
            raise Incomplete("no IHDR chunk first")
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            try:
                size += len(idat.decompress(body))
            except zlib.error as e:
                raise Incomplete(f"undecodable image data ({e})") from None
        elif kind == b"IEND":
            ended = True
            pos = end
            break
        pos = end
    if header is None or not ended:
        raise Incomplete("cut off before its end (no IEND)")
    w, h, depth, colour, _, _, interlace = header
    ch = _PNG_CHANNELS.get(colour)
    if ch is None:
        raise Incomplete(f"unknown PNG colour type {colour}")
    if interlace == 0:
        row = (w * ch * depth + 7) // 8
        if size != h * (row + 1) or not idat.eof:
            raise Incomplete(f"its image data holds {size} bytes, not the {h * (row + 1)} a {w}x{h} image needs")
    if (width, height) != (None, None) and (w, h) != (width, height):
        raise Incomplete(f"it is {w}x{h}, not {width}x{height}")
    if channels is not None and ch != channels:
        raise Incomplete(f"it has {ch} channels, not {channels}")


def verify_size(expected: int) -> Callable[[str], None]:
    def check(path: str) -> None:
        got = os.path.getsize(path)
        if got != expected:
            raise Incomplete(f"{got} of {expected} bytes were written")
    return check


def verify_any(path: str) -> None:
    """By the file's kind: a .png is verified as a PNG; anything else must not be empty."""
    if path.lower().endswith(".png"):
        verify_png(path)
    elif os.path.getsize(path) == 0:
        raise Incomplete("it is empty")


# ---------------------------------------------------------------------------------------------
# Writing


def _folder_of(path: str) -> str:
    from iriscompile.files.places import check_path_length

    check_path_length(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UserError(f"the output folder {folder} does not exist", "create it first")
    if not os.access(folder, os.W_OK):
        raise UserError(f"the output folder {folder} is not writable")
    return folder


def disk_full(folder: str, margin: int = 1 << 20) -> bool:
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < margin or (st.f_files > 0 and st.f_favail == 0)


def disk_hint(folder: str) -> str:
    return "the disk is full" if disk_full(folder) else ""


def _cannot(path: str, why: str, folder: str) -> UserError:
    return UserError(f"cannot write {path}: {why}", disk_hint(folder))


def _utf8(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def temp_path(path: PathLike, suffix: str = ".tmp") -> str:
    """A new, empty, private temporary file beside `path` (same filesystem, so rename is atomic).
    Its name keeps the extension: OpenImageIO picks its writer from it."""
    path = os.fspath(path)
    folder = _folder_of(path)
    _refuse_input(path)
    base, ext = os.path.splitext(os.path.basename(path))
    base = _shortened(base, folder, len(f"..XXXXXXXX{suffix}{ext}".encode("utf-8", "surrogateescape")))
    if ext.lower() in (".png", ".tif", ".tiff", ".exr", ".jpg", ".jpeg") and not _utf8(os.path.abspath(path)):
        # OpenImageIO is given names as UTF-8 text: one that is not (bytes kept as surrogates under
        # a C locale) cannot be written by it, so say so rather than fail inside it
        raise UserError(f"cannot write the image {path}: its name is not UTF-8",
                        "OpenImageIO writes images only to UTF-8 file names; choose another name")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=suffix + ext, dir=folder)
    except OSError as e:
        raise _cannot(path, e.strerror, folder) from None
    os.close(fd)
    return tmp


def _shortened(base: str, folder: str, extra: int) -> str:
    """`base` cut (at a character) so that a temporary name of `extra` more bytes fits the
    folder's longest name: a 250-byte output name is fine, its temporary neighbour too."""
    try:
        longest = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        longest = 255
    raw = base.encode("utf-8", "surrogateescape")
    room = max(1, longest - extra)
    if len(raw) <= room:
        return base
    return raw[:room].decode("utf-8", "ignore") or "x"


def publish(tmp: str, path: PathLike, verify: Optional[Callable[[str], None]] = verify_any,
            seal: bool = False, durable: Optional[bool] = None) -> str:
    """Verify a finished temporary file, make it readable as a normal file is (mkstemp makes 0600;
    renders and catalogs are meant to be shared), flush it to the disk and rename it to `path`.
    On any failure the temporary file is removed and `path` is untouched. `seal`: a cache entry,
    whose digest is recorded beside it (`cached`). `durable` (default: not a cache entry): flushed
    to the disk before the rename. A cache entry is not: its digest is checked before every use,
    so one that a crash or a full disk spoilt after the fact is made again; and a catalog item
    wrote ~120 of them, each fsync a wait on a shared disk."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        _refuse_input(path)
        if verify is not None:
            try:
                verify(tmp)
            except Incomplete as e:
                raise UserError(f"cannot write {path}: the finished file is incomplete: {e}",
                                disk_hint(folder) or "nothing was published") from None
        if seal:
            _seal(tmp, path)
        try:
            os.chmod(tmp, _mode_for(path))
            if durable if durable is not None else not seal:
                fd = os.open(tmp, os.O_RDONLY)
                try:
                    os.fsync(fd)       # a delayed-allocation disk reports "full" here, not at write()
                finally:
                    os.close(fd)
            os.replace(tmp, path)
        except OSError as e:
            raise _cannot(path, e.strerror, folder) from None
    except BaseException:
        _discard(tmp)
        raise
    return path


def _mode_for(path: str) -> int:
    """An existing file keeps its permissions (a private 0600 recipe stays private); a new one is
    readable as a normal file is (0666 less the umask)."""
    import stat

    try:
        st = os.lstat(path)
        if stat.S_ISREG(st.st_mode):
            return stat.S_IMODE(st.st_mode) & 0o777
    except OSError:
        pass
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _discard(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def write_bytes(path: PathLike, data: bytes, verify: Optional[Callable[[str], None]] = None,
                durable: bool = True) -> str:
    path = os.fspath(path)
    tmp = temp_path(path)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
    except OSError as e:
        _discard(tmp)
        raise _cannot(path, e.strerror, os.path.dirname(tmp)) from None
    except BaseException:
        _discard(tmp)
        raise
    return publish(tmp, path, verify or verify_size(len(data)), durable=durable)


def write_text(path: PathLike, text: str) -> str:
    """A text file (UTF-8), whole or not at all."""
    # surrogateescape: file names that are not UTF-8 (a .d file lists them) are written back as
    # the bytes they were read from
    return write_bytes(path, text.encode("utf-8", "surrogateescape"))


def write_via(path: PathLike, write: Callable[[str], object], verify: Callable[[str], None] = verify_any,
              seal: bool = False) -> str:
    """Let another writer (OpenImageIO's ImageBuf.write, povray) fill a temporary file, then verify
    and publish it. `write(tmp)` returning False, or raising OSError, is a failure."""
    path = os.fspath(path)
    tmp = temp_path(path)
    try:
        try:
            ok = write(tmp)
        except OSError as e:
            raise _cannot(path, e.strerror or str(e), os.path.dirname(tmp)) from None
        if ok is False:
            raise _cannot(path, "the image writer failed", os.path.dirname(tmp))
    except BaseException:
        _discard(tmp)
        raise
    return publish(tmp, path, verify, seal)


def copy_file(src: PathLike, dst: PathLike) -> str:
    """A byte-for-byte copy, verified by size (the bundle's maps and templates)."""
    with open(src, "rb") as f:
        data = f.read()
    return write_bytes(dst, data)


# ---------------------------------------------------------------------------------------------
# PNG


def write_png(path: PathLike, pixels, *, bits: int = 8, metadata: Optional[Dict[str, object]] = None,
              dpi: Optional[float] = None, straight_alpha: bool = True, colourspace: Optional[str] = "sRGB",
              channel_names: Optional[Sequence[str]] = None, seal: bool = False, compression: int = 1,
              durable: Optional[bool] = None) -> str:
    """Write HxWxC (C = 1..4) values in 0..1, already encoded, to a PNG of 8 or 16 bits: whole,
    verified and renamed into place, or not at all. Options as PngWriter's."""
    import numpy as np

    px = np.asarray(pixels, dtype=np.float32)
    if px.ndim == 2:
        px = px[..., None]
    h, w, c = px.shape
    with PngWriter(path, w, h, c, bits=bits, metadata=metadata, dpi=dpi, straight_alpha=straight_alpha,
                   colourspace=colourspace, channel_names=channel_names, seal=seal,
                   compression=compression, durable=durable) as png:
        png.write_rows(0, px)
    return os.fspath(path)


def quantise(pixels, bits: int):
    """Values in 0..1 as the PNG writer stores them: clipped, scaled, rounded (not truncated)."""
    import numpy as np

    data = np.clip(np.asarray(pixels, dtype=np.float32), 0.0, 1.0)
    data *= 65535.0 if bits == 16 else 255.0
    return np.rint(data, out=data).astype(np.uint16 if bits == 16 else np.uint8)


class PngWriter:
    """A PNG written a band of rows at a time, top to bottom, into a temporary file beside the
    target; close() verifies it and renames it over the target only when every row is in. On an
    error, or if the `with` block ends early, the temporary file is removed and the target is
    untouched. Lets a producer write the first rows while it computes the next (`flatten`).

    Rows are HxWxC values in 0..1, already encoded (e.g. sRGB). Values are rounded here, not by
    OpenImageIO, so the bytes do not depend on its conversion. straight_alpha: the 4th channel is
    straight alpha, as PNG defines it (OIIO is told so and writes the colours as given).
    colourspace "sRGB", "linear" (gAMA 1.0: opacity maps) or None (no colour chunk). dpi: PNG's pHYs.
    metadata: extra attributes as PNG text chunks (OIIO drops numeric ones, so numbers as text).
    seal: a cache entry (publish). compression: the zlib level (flatten's disc uses 0).
    durable: flushed to the disk before the rename (publish's default: unless a cache entry)."""

    def __init__(self, path: PathLike, width: int, height: int, channels: int, *, bits: int = 8,
                 metadata: Optional[Dict[str, object]] = None, dpi: Optional[float] = None,
                 straight_alpha: bool = True, colourspace: Optional[str] = "sRGB",
                 channel_names: Optional[Sequence[str]] = None, seal: bool = False, compression: int = 1,
                 durable: Optional[bool] = None):
        import OpenImageIO as oiio

        if bits not in (8, 16):
            raise ValueError("bits must be 8 or 16")
        self.path = os.fspath(path)
        self.width, self.height, self.channels = width, height, channels
        self.bits, self.rows_written, self.seal, self.durable = bits, 0, seal, durable
        spec = oiio.ImageSpec(width, height, channels, oiio.UINT16 if bits == 16 else oiio.UINT8)
        # Fast zlib, no row filters: 4x faster to write a 16-bit RGBA disc, and hardly larger.
        spec.attribute("png:compressionLevel", compression)
        spec.attribute("png:filter", 8)  # PNG_FILTER_NONE
        if channel_names:
            spec.channelnames = tuple(channel_names)
        if channels == 4:
            spec.alpha_channel = 3
            if straight_alpha:
                spec.attribute("oiio:UnassociatedAlpha", 1)
        if colourspace is not None:      # None: no colour chunk, as the optimiser's composites have
            spec.attribute("oiio:ColorSpace", "lin_rec709" if colourspace == "linear" else "sRGB")
        if dpi is not None:
            spec.attribute("XResolution", float(dpi))
            spec.attribute("YResolution", float(dpi))
            spec.attribute("ResolutionUnit", "in")
            spec.attribute("PixelAspectRatio", 1.0)
        for k, v in (metadata or {}).items():
            spec.attribute(k, v if isinstance(v, str) else (f"{v:.6g}" if isinstance(v, float) else str(v)))
        self.tmp = temp_path(self.path)
        self.out = oiio.ImageOutput.create(self.tmp)
        if self.out is None or not self.out.open(self.tmp, spec):
            err = oiio.geterror() if self.out is None else self.out.geterror()
            self.out = None
            self._discard()
            raise _cannot(self.path, err.strip() or "the PNG writer failed", os.path.dirname(self.tmp))

    def write_rows(self, y: int, rows) -> None:
        """Rows y .. y + len(rows) - 1; PNG is written in order, so y must follow the last row."""
        import numpy as np

        px = np.asarray(rows, dtype=np.float32)
        if px.ndim == 2:
            px = px[..., None]
        if y != self.rows_written or px.shape[1:] != (self.width, self.channels) or y + len(px) > self.height:
            raise ValueError(f"rows {y}..{y + len(px) - 1} of shape {px.shape} do not continue a "
                             f"{self.width}x{self.height}x{self.channels} image at row {self.rows_written}")
        data = quantise(px, self.bits)
        if not self.out.write_scanlines(y, y + len(data), 0, np.ascontiguousarray(data)):
            raise _cannot(self.path, self.out.geterror().strip() or "the PNG writer failed",
                          os.path.dirname(self.tmp))
        self.rows_written += len(data)

    def close(self) -> None:
        """Finish the file, verify it, and put it in place of the target (all rows must be in)."""
        if self.rows_written != self.height:
            self._discard()
            raise ValueError(f"{self.rows_written} of {self.height} rows written")
        ok = self.out.close()
        err = self.out.geterror() if not ok else ""
        self.out = None
        if not ok:
            self._discard()
            raise _cannot(self.path, err.strip() or "the PNG writer failed", os.path.dirname(self.tmp))
        publish(self.tmp, self.path, lambda t: verify_png(t, self.width, self.height, self.channels), self.seal,
                self.durable)

    def _discard(self) -> None:
        if self.out is not None:
            self.out.close()
            self.out = None
        _discard(self.tmp)

    def __enter__(self) -> "PngWriter":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.close()
        else:
            self._discard()


def work_folder(beside: PathLike, prefix: str = ".iriscompile-") -> str:
    """A private temporary folder beside an output (renames from it stay on one filesystem)."""
    folder = _folder_of(os.fspath(beside))
    try:
        return tempfile.mkdtemp(prefix=prefix, dir=folder)
    except OSError as e:
        raise UserError(f"cannot make a work folder in {folder}: {e.strerror}", disk_hint(folder)) from None
