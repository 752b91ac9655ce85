"""`.npz` bytes <-> arrays with zlib-ng's deflate and inflate: the raw-layer samples' hot path.

A training loader that composites on the fly (`data.composite`) decodes two 640x480 `.npz`
entries per sample; with the standard library's zlib that inflate was most of the loader's time
(docs/dataset_format.md). zlib-ng inflates the same deflate streams several times faster and
gives the same bytes (inflate output is fixed by the stream), so the files stay plain `.npz` that
`np.load` reads. The zip directory is read with `zipfile`; only each entry's data is inflated here,
its CRC-32 checked as `zipfile` would.

A build deflates both cameras' layers of every raw sample (`raw_layers: true`): with zlib at
level 6 encoding one took 231 ms on average over the demo frame's five cameras, with zlib-ng at
the same level 107 ms, to 1.001x the bytes (`benchmarks/bench_shards.py --only-raw`). `zipfile`
only deflates through the standard library's zlib, so `write_npz` lays out the zip itself: a
local header before each deflated entry, then the central directory (APPNOTE 4.3.7, 4.3.12,
4.3.16), with the fields `zipfile.ZipFile.writestr` writes, no zip64 (a sample's entries are
megabytes).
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


_CENTRAL_HEADER = struct.Struct("<4s4B4HL2L5H2L")
"""A central directory entry (APPNOTE 4.3.12), before its name."""
_END_RECORD = struct.Struct("<4s4H2LH")
"""The end of central directory record (APPNOTE 4.3.16)."""
_DEFLATE_LEVEL = 6  # zlib's default, what `np.savez_compressed` uses
_VERSION = 20  # needed to extract (deflate), and made by, as zipfile writes them
_UNIX = 3  # "made by" host system: the external attributes are Unix modes
_DOS_DATE_1980 = (1 << 5) | 1  # 1980-01-01 in DOS date format; time 00:00:00 is 0
_MODE = 0o644 << 16  # -rw-r--r-- in the external attributes' high 16 bits
_ZIP32_MAX = 0xFFFFFFFF
_UTF8_NAME = 0x800  # general purpose flag bit 11: the name is UTF-8 (zipfile sets it for non-ASCII)


class NpzError(ValueError):
    """The bytes are no readable `.npz`; the message names the entry."""


def write_npz(arrays: dict[str, np.ndarray]) -> bytes:
    """`.npz` bytes of `arrays` (name -> array, stored as `name.npy` in the given order, deflated
    at level 6 by zlib-ng, every timestamp 1980-01-01 00:00, mode 0644), the same bytes for the same
    arrays. Raises NpzError when an array holds Python objects or the archive would need zip64."""
    out = io.BytesIO()
    directory = []
    for name, array in arrays.items():
        a = np.asarray(array)
        if a.dtype.hasobject:
            raise NpzError(f"{name}.npy: holds Python objects (not storable without pickles)")
        npy = io.BytesIO()
        np.lib.format.write_array(npy, np.ascontiguousarray(a), allow_pickle=False)
        body = npy.getbuffer()
        deflate = zlib_ng.compressobj(_DEFLATE_LEVEL, zlib_ng.DEFLATED, _RAW_DEFLATE)
        packed = deflate.compress(body) + deflate.flush()
        offset, fname = out.tell(), f"{name}.npy".encode()
        flags = 0 if fname.isascii() else _UTF8_NAME
        if max(len(body), len(packed), offset) > _ZIP32_MAX:
            raise NpzError(f"{name}.npy: {len(body)} bytes at offset {offset} need zip64 (not written)")
        fields = (flags, zipfile.ZIP_DEFLATED, 0, _DOS_DATE_1980, zlib_ng.crc32(body), len(packed), len(body))
        out.write(_LOCAL_HEADER.pack(_LOCAL_SIGNATURE, _VERSION, 0, *fields, len(fname), 0))
        out.write(fname)
        out.write(packed)
        directory.append((fname, fields, offset))
    start = out.tell()
    for fname, fields, offset in directory:
        out.write(_CENTRAL_HEADER.pack(b"PK\x01\x02", _VERSION, _UNIX, _VERSION, 0, *fields,
                                       len(fname), 0, 0, 0, 0, _MODE, offset))  # fmt: skip
        out.write(fname)
    size = out.tell() - start
    if start > _ZIP32_MAX or len(directory) > 0xFFFF:
        raise NpzError(f"{len(directory)} entries, directory at offset {start}: need zip64 (not written)")
    out.write(_END_RECORD.pack(b"PK\x05\x06", 0, 0, len(directory), len(directory), size, start, 0))
    return out.getvalue()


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
