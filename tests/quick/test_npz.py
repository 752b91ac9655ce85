"""The raw layers' `.npz` reader (zlib-ng's inflate) against numpy's own `np.load`."""

import io
import tracemalloc
import zipfile

import numpy as np
import pytest

from generator.dataset.codec import encode_npz
from generator.dataset.npz import NpzError, read_npz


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
