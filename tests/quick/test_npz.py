"""The raw layers' `.npz` reader (zlib-ng's inflate) against numpy's own `np.load`."""

import io
import tracemalloc
import zipfile

import numpy as np
import pytest

from generator.dataset.codec import encode_npz
from generator.dataset.npz import NpzError, read_npz, write_npz


def _arrays():
    rng = np.random.default_rng(3)
    return {
        "f16": rng.normal(size=(17, 23, 3)).astype(np.float16),
        "f32": rng.normal(size=(40, 31)).astype(np.float32),
        "mask": rng.random((9, 8)) > 0.5,
        "u8": rng.integers(0, 255, (5, 7), dtype=np.uint8),
        "fortran": np.asfortranarray(rng.normal(size=(6, 4))),
        "scalar": np.array(7, np.int64),
        "empty": np.zeros((0, 0, 3), np.float16),
        "big_endian": np.arange(12, dtype=">u4").reshape(3, 4),
    }


def _savez(arrays, compressed: bool) -> bytes:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    return buf.getvalue()


@pytest.mark.parametrize("compressed", [True, False])
def test_read_npz_gives_what_np_load_gives(compressed):
    data = _savez(_arrays(), compressed)
    got = read_npz(data)
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        assert sorted(got) == sorted(z.files)
        for k in z.files:
            want = z[k]
            assert got[k].dtype == want.dtype and got[k].shape == want.shape, k
            assert np.array_equal(got[k], want), k


def test_read_npz_reads_the_codecs_own_npz():
    arrays = {k: v for k, v in _arrays().items() if v.ndim}  # encode_npz stores a 0-d array as (1,)
    got = read_npz(encode_npz(arrays))
    assert all(np.array_equal(got[k], v) and got[k].dtype == v.dtype for k, v in arrays.items())


@pytest.mark.parametrize("compressed", [True, False])
def test_a_corrupt_entry_is_named(compressed):
    """A flipped byte inside an entry's data: inflate or, for a stored entry (nothing to inflate),
    the CRC-32 check must catch it."""
    data = bytearray(_savez({"a": np.zeros(64, np.float32), "b": np.arange(4096.0)}, compressed))
    info = zipfile.ZipFile(io.BytesIO(bytes(data))).getinfo("b.npy")
    data[info.header_offset + 30 + len("b.npy") + len(info.extra) + info.compress_size // 2] ^= 0x55
    with pytest.raises(NpzError, match="b.npy"):
        read_npz(bytes(data))


def test_cut_or_foreign_bytes_are_refused():
    data = encode_npz({"a": np.arange(100.0)})
    for bad in (data[:40], b"not a zip at all", data[: len(data) // 2]):
        with pytest.raises(NpzError):
            read_npz(bad)


def test_pickled_objects_are_refused():
    buf = io.BytesIO()
    np.savez(buf, obj=np.array([{"x": 1}], dtype=object))
    with pytest.raises(NpzError, match="obj.npy.*objects"):
        read_npz(buf.getvalue())


def test_a_directory_that_lies_about_the_size_is_refused_without_allocating_it():
    data = bytearray(encode_npz({"a": np.arange(1000.0)}))
    info = zipfile.ZipFile(io.BytesIO(bytes(data))).getinfo("a.npy")
    directory = data.rindex(b"PK\x01\x02")  # the central directory's entry for a.npy
    data[directory + 24 : directory + 28] = (2**32 - 2).to_bytes(4, "little")  # uncompressed size
    assert info.file_size < 2**20
    tracemalloc.start()
    try:
        with pytest.raises(NpzError, match="a.npy"):
            read_npz(bytes(data))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2**26, f"{peak} bytes allocated for a {info.compress_size}-byte entry"


def _zipfile_npz(arrays: dict, level: int) -> bytes:
    """The same archive as `zipfile` writes it (the writer `write_npz` replaced), deflated by the
    standard library's zlib at `level`."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, a in arrays.items():
            npy = io.BytesIO()
            np.lib.format.write_array(npy, np.ascontiguousarray(a), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, npy.getvalue(), compresslevel=level)
    return buf.getvalue()


_FIELDS = ("filename", "date_time", "compress_type", "external_attr", "internal_attr", "create_system",
           "create_version", "extract_version", "flag_bits", "CRC", "file_size", "extra",
           "comment")  # fmt: skip


def test_write_npz_is_the_zip_that_zipfile_writes_and_np_load_reads():
    arrays = {k: v for k, v in _arrays().items() if v.ndim}
    arrays["größe"] = np.arange(3)  # a non-ASCII name: flagged UTF-8, as zipfile does
    data = write_npz(arrays)
    zf = zipfile.ZipFile(io.BytesIO(data))
    assert zf.testzip() is None  # every entry inflates to its CRC-32
    want = zipfile.ZipFile(io.BytesIO(_zipfile_npz(arrays, 6))).infolist()
    assert [[getattr(i, f) for f in _FIELDS] for i in zf.infolist()] == [
        [getattr(i, f) for f in _FIELDS] for i in want
    ]
    assert [zf.read(i) for i in zf.infolist()] == [
        zipfile.ZipFile(io.BytesIO(_zipfile_npz(arrays, 6))).read(i) for i in want
    ]
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        assert z.files == list(arrays)  # in the order given
        for k, v in arrays.items():
            assert z[k].dtype == v.dtype and np.array_equal(z[k], v), k
    assert write_npz(arrays) == data  # the same bytes every time (resumed builds repeat them)


def test_write_npz_deflates_as_tightly_as_zlib_level_6():
    """Render-like layers: smooth half floats with noise, a depth ramp, a mask. zlib-ng's level 6
    gives 1.05x zlib's level-6 bytes on these (1.0003x on a production build's raw layers); its
    level 1, faster and looser, 1.26x (1.24x on the build's), which would store the raw shards that
    much larger."""
    rng = np.random.default_rng(5)
    ramp = np.linspace(0, 1, 320, dtype=np.float32)[None, :, None] * np.ones((240, 1, 3), np.float32)
    arrays = {
        "combined": (ramp + rng.normal(0, 0.02, ramp.shape)).astype(np.float16),
        "depth": (0.4 + 0.1 * ramp[..., 0]).astype(np.float32),
        "mask": ramp[..., 0] > 0.5,
    }
    ours, zlib6 = len(write_npz(arrays)), len(_zipfile_npz(arrays, 6))
    assert abs(ours / zlib6 - 1) < 0.1, (ours, zlib6)


def test_write_npz_refuses_objects_naming_the_entry():
    with pytest.raises(NpzError, match="obj.npy.*objects"):
        write_npz({"fine": np.zeros(3), "obj": np.array([{"x": 1}], dtype=object)})
