"""`.npz` bytes -> arrays, with zlib-ng's inflate: the raw-layer samples' hot path.

A training loader that composites on the fly (`data.composite`) decodes two 640x480 `.npz`
entries per sample; with the standard library's zlib that inflate was most of the loader's time
(docs/dataset_format.md). zlib-ng inflates the same deflate streams several times faster and
gives the same bytes (inflate output is fixed by the stream), so the files stay plain `.npz` that
`np.load` reads. The zip directory is read with `zipfile`; only each entry's data is inflated here,
its CRC-32 checked as `zipfile` would.
"""

from __future__ import annotations

import io
import struct
import zipfile

import numpy as np
from zlib_ng import zlib_ng

_LOCAL_HEADER = struct.Struct("<4s2B4HL2L2H")
"""A zip entry's local file header (APPNOTE 4.3.7); its last two fields are the lengths of the
name and the extra field that precede the entry's data."""
_LOCAL_SIGNATURE = b"PK\x03\x04"
_READ_HEADER = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
_RAW_DEFLATE = -15  # wbits of a zip entry's headerless deflate stream


class NpzError(ValueError):
    """The bytes are no readable `.npz`; the message names the entry."""


def read_npz(data: bytes) -> dict[str, np.ndarray]:
    """Every array of an `.npz` (stored or deflated entries, `allow_pickle=False`), by name without
    `.npy`. The arrays are read-only views of the inflated bytes (a caller that keeps or writes
    them copies them; `codec` does so as it puts the layers into their frame). Raises NpzError
    naming the broken entry."""
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, OSError, EOFError) as err:
        raise NpzError(f"not a zip archive: {err}") from None
    view = memoryview(data)
    out = {}
    for info in zf.infolist():
        name = info.filename[: -len(".npy")] if info.filename.endswith(".npy") else info.filename
        out[name] = _npy(_entry_bytes(view, info), info.filename)
    return out


def _entry_bytes(view: memoryview, info: zipfile.ZipInfo) -> bytes:
    """The uncompressed bytes of one zip entry, CRC-checked."""
    start = info.header_offset
    header = bytes(view[start : start + _LOCAL_HEADER.size])
    if len(header) < _LOCAL_HEADER.size or not header.startswith(_LOCAL_SIGNATURE):
        raise NpzError(f"{info.filename}: bad local header")
    fields = _LOCAL_HEADER.unpack(header)
    begin = start + _LOCAL_HEADER.size + fields[-2] + fields[-1]
    raw = view[begin : begin + info.compress_size]
    if len(raw) < info.compress_size:
        raise NpzError(f"{info.filename}: cut short ({len(raw)} of {info.compress_size} bytes)")
    if info.flag_bits & 0x1:
        raise NpzError(f"{info.filename}: encrypted")
    if info.compress_type == zipfile.ZIP_STORED:
        body = bytes(raw)
    elif info.compress_type == zipfile.ZIP_DEFLATED:
        try:
            # the output buffer at the size the directory claims, but never beyond what deflate can
            # expand to (1032:1), so that a lying directory cannot make it allocate without bound
            body = zlib_ng.decompress(raw, _RAW_DEFLATE, min(info.file_size, 1032 * len(raw) + 1024))
        except zlib_ng.error as err:
            raise NpzError(f"{info.filename}: {err}") from None
    else:
        raise NpzError(f"{info.filename}: compression {info.compress_type} (only stored or deflated)")
    if len(body) != info.file_size or zlib_ng.crc32(body) != info.CRC:
        raise NpzError(f"{info.filename}: CRC or size mismatch (the entry is corrupt)")
    return body


def _npy(body: bytes, where: str) -> np.ndarray:
    """One `.npy` file's array, without pickles."""
    f = io.BytesIO(body)
    try:
        version = np.lib.format.read_magic(f)
        if version not in _READ_HEADER:
            raise ValueError(f"npy format version {version} is not supported")
        shape, fortran, dtype = _READ_HEADER[version](f)
    except ValueError as err:
        raise NpzError(f"{where}: {err}") from None
    if dtype.hasobject:
        raise NpzError(f"{where}: holds Python objects (not loadable without pickles)")
    count = int(np.prod(shape, dtype=np.int64))
    offset = f.tell()
    if len(body) - offset != count * dtype.itemsize:
        raise NpzError(f"{where}: {len(body) - offset} data bytes for shape {shape} {dtype}")
    return np.frombuffer(body, dtype, count, offset).reshape(shape, order="F" if fortran else "C")
