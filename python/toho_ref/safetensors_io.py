"""Reader and writer for the safetensors container of docs/WEIGHTS.md (numpy + json + struct).

Layout: ``[u64 little-endian N][N bytes of JSON header, padded with spaces][data]``. The header
maps each tensor name to ``{"dtype", "shape", "data_offsets"}`` (offsets relative to the start of
the data section) and may hold ``__metadata__``, an object of string values.

Only F32, F16 and BF16 are supported. The reader validates the whole header before touching any
tensor byte and raises ``ValueError`` naming the file and the tensor or field that is wrong.
"""
from __future__ import annotations

import json
import math
import os
import struct
import tempfile
from typing import Dict, Mapping, Optional, Tuple, Union

import numpy as np

from .bounded_json import check_json_text

# Same limit as the C++ reader (weights_format/safetensors.hpp: 100 << 20).
MAX_HEADER_BYTES = 100 << 20
MAX_TENSORS = 65536  # as weights_format/safetensors.hpp: kMaxTensors

DTYPE_SIZES = {"F32": 4, "F16": 2, "BF16": 2}
METADATA_KEY = "__metadata__"
_ENTRY_FIELDS = ("dtype", "shape", "data_offsets")

RawTensor = Tuple[str, Tuple[int, ...], bytes]


# ----------------------------------------------------------------------------------------------
# dtype conversion
# ----------------------------------------------------------------------------------------------

def f32_to_bf16_bits(values: np.ndarray) -> np.ndarray:
    """float32 -> bfloat16 bit patterns (uint16), round to nearest, ties to even.

    NaNs stay NaNs (quiet bit set, sign and top payload kept), like the C++ engine."""
    f = np.ascontiguousarray(values, dtype="<f4")
    bits = f.view("<u4").astype(np.uint64)
    rounding = np.uint64(0x7FFF) + ((bits >> np.uint64(16)) & np.uint64(1))
    rounded = ((bits + rounding) >> np.uint64(16)).astype(np.uint16)
    nan = np.isnan(f)
    if nan.any():
        quiet = ((bits >> np.uint64(16)) | np.uint64(0x40)).astype(np.uint16)
        rounded = np.where(nan, quiet, rounded)
    return rounded.astype("<u2")


def bf16_bits_to_f32(bits: np.ndarray) -> np.ndarray:
    """bfloat16 bit patterns (uint16) -> float32 (exact)."""
    b = np.ascontiguousarray(bits, dtype="<u2").astype("<u4") << np.uint32(16)
    return b.view("<f4").astype(np.float32)


def encode(array: np.ndarray, dtype: str) -> bytes:
    """The little-endian bytes of ``array`` (any real dtype) stored as ``dtype``."""
    a = np.asarray(array)
    if a.dtype.kind not in "fiub":
        raise ValueError(f"cannot store numpy dtype {a.dtype} as {dtype}")
    if dtype == "F32":
        return np.ascontiguousarray(a, dtype="<f4").tobytes()
    if dtype == "F16":
        if a.dtype != np.float16:
            a = a.astype(np.float32)  # one rounding step: f32 -> f16 (numpy rounds to nearest even)
        with np.errstate(over="ignore"):  # out of range -> inf, as the C++ writer does
            return np.ascontiguousarray(a, dtype="<f2").tobytes()
    if dtype == "BF16":
        return f32_to_bf16_bits(np.asarray(a, dtype=np.float32)).tobytes()
    raise ValueError(f"unsupported dtype {dtype!r} (supported: F32, F16, BF16)")


def decode(dtype: str, shape: Tuple[int, ...], data: bytes) -> np.ndarray:
    """float32 array of ``shape`` from the raw little-endian bytes of ``dtype``."""
    if dtype == "F32":
        out = np.frombuffer(data, dtype="<f4").astype(np.float32)
    elif dtype == "F16":
        out = np.frombuffer(data, dtype="<f2").astype(np.float32)
    elif dtype == "BF16":
        out = bf16_bits_to_f32(np.frombuffer(data, dtype="<u2"))
    else:
        raise ValueError(f"unsupported dtype {dtype!r} (supported: F32, F16, BF16)")
    return out.reshape(shape)


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------

def _is_uint(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _reject_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


def _pairs_rejecting_duplicates(pairs):
    seen = {}
    for key, value in pairs:
        if key in seen:
            raise _DuplicateKey(key)
        seen[key] = value
    return seen


class _DuplicateKey(Exception):
    def __init__(self, key):
        super().__init__(key)
        self.key = key


def parse_header(blob: bytes, source: str = "<bytes>"):
    """Validates a whole file image. Returns (entries, metadata, data_offset) where entries is a
    list of (name, dtype, shape, begin, end) in header order."""
    def fail(what: str):
        raise ValueError(f"{source}: {what}")

    size = len(blob)
    if size < 8:
        fail(f"file has {size} bytes, too short for a safetensors header")
    (n,) = struct.unpack("<Q", blob[:8])
    if n > MAX_HEADER_BYTES:
        fail(f"header length {n} is over the 100 MB limit ({MAX_HEADER_BYTES} bytes)")
    if n > size - 8:
        fail(f"header length {n} runs past the end of the file ({size} bytes)")
    try:
        text = bytes(blob[8:8 + n]).decode("utf-8")
    except UnicodeDecodeError as e:
        fail(f"header is not valid UTF-8: {e}")
    try:
        check_json_text(text)
        header = json.loads(text, object_pairs_hook=_pairs_rejecting_duplicates,
                            parse_constant=_reject_constant)
    except _DuplicateKey as e:
        fail(f"header names '{e.key}' twice")
    except ValueError as e:
        fail(f"header: not valid JSON: {e}")
    if not isinstance(header, dict):
        fail("header is not a JSON object")
    tensors = len(header) - (METADATA_KEY in header)
    if tensors > MAX_TENSORS:
        fail(f"header names {tensors} tensors, over the limit of {MAX_TENSORS}")

    data_offset = 8 + n
    data_size = size - data_offset
    metadata: Dict[str, str] = {}
    entries = []
    for name, value in header.items():
        if name == METADATA_KEY:
            if not isinstance(value, dict):
                fail("__metadata__ is not an object")
            for key, text_value in value.items():
                if not isinstance(text_value, str):
                    fail(f"__metadata__ value '{key}' is not a string")
                metadata[key] = text_value
            continue
        where = f"tensor '{name}'"
        if not isinstance(value, dict):
            fail(f"{where}: header entry is not an object")
        for key in value:
            if key not in _ENTRY_FIELDS:
                fail(f"{where}: unknown field '{key}'")
        dtype = value.get("dtype")
        if not isinstance(dtype, str):
            fail(f"{where}: 'dtype' is missing or not a string")
        if dtype not in DTYPE_SIZES:
            fail(f"{where}: unsupported dtype {dtype} (supported: F32, F16, BF16)")
        shape = value.get("shape")
        if not isinstance(shape, list):
            fail(f"{where}: 'shape' is missing or not an array")
        for dim in shape:
            if not _is_uint(dim):
                fail(f"{where}: shape entry {json.dumps(dim)} is not a non-negative integer")
        offsets = value.get("data_offsets")
        if not (isinstance(offsets, list) and len(offsets) == 2 and all(_is_uint(o) for o in offsets)):
            fail(f"{where}: 'data_offsets' must be two non-negative integers")
        begin, end = offsets
        if begin > end:
            fail(f"{where}: data_offsets [{begin}, {end}] end before they begin")
        if end > data_size:
            fail(f"{where}: data_offsets end at byte {end} but the data section has {data_size} "
                 f"bytes (truncated file?)")
        expected = math.prod(shape) * DTYPE_SIZES[dtype]
        if expected != end - begin:
            need = "more than 2^64" if expected >= 1 << 64 else str(expected)
            fail(f"{where}: shape x dtype needs {need} bytes, data_offsets give {end - begin} "
                 f"(shape {shape}, {dtype})")
        entries.append((name, dtype, tuple(shape), begin, end))

    covered = 0
    for name, _, _, begin, end in sorted(entries, key=lambda e: (e[3], e[4])):
        if begin < covered:
            fail(f"tensor '{name}' (bytes {begin}..{end}) overlaps the tensor before it, which ends "
                 f"at byte {covered}")
        if begin > covered:
            fail(f"bytes {covered}..{begin} of the data section belong to no tensor (the next is "
                 f"'{name}')")
        covered = end
    if covered != data_size:
        fail(f"the data section has {data_size} bytes but the tensors cover {covered} (data past "
             f"the last tensor)")
    return entries, metadata, data_offset


def read_safetensors(path) -> Tuple[Dict[str, np.ndarray], Dict[str, str], Dict[str, RawTensor]]:
    """Reads and validates a safetensors file.

    Returns ``(tensors, metadata, raw)``: tensors maps name -> float32 ndarray (converted from
    F16/BF16), metadata the ``__metadata__`` strings, raw maps name -> (dtype, shape, bytes)."""
    with open(path, "rb") as f:
        blob = f.read()
    return parse_safetensors_bytes(blob, str(path))


def parse_safetensors_bytes(blob: bytes, source: str = "<bytes>"):
    entries, metadata, data_offset = parse_header(blob, source)
    tensors: Dict[str, np.ndarray] = {}
    raw: Dict[str, RawTensor] = {}
    for name, dtype, shape, begin, end in entries:
        data = bytes(blob[data_offset + begin:data_offset + end])
        raw[name] = (dtype, shape, data)
        tensors[name] = decode(dtype, shape, data)
    return tensors, metadata, raw


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------

TensorValue = Union[np.ndarray, RawTensor]


def serialize_safetensors(tensors: Mapping[str, TensorValue], metadata: Optional[Mapping[str, str]] = None,
                          dtypes: Optional[Mapping[str, str]] = None) -> bytes:
    """The file image. Each value is an ndarray (stored as ``dtypes[name]``, default F32) or a raw
    ``(dtype, shape, bytes)`` triple as returned by read_safetensors (stored byte for byte)."""
    metadata = dict(metadata or {})
    dtypes = dict(dtypes or {})
    for key, value in metadata.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise ValueError(f"metadata entry {key!r} must map a string to a string")
    unknown = sorted(set(dtypes) - set(tensors))
    if unknown:
        raise ValueError(f"dtypes names tensors that are not given: {unknown}")

    header: Dict[str, object] = {}
    if metadata:
        header[METADATA_KEY] = metadata
    chunks = []
    offset = 0
    for name in sorted(tensors):
        if not isinstance(name, str) or not name or name == METADATA_KEY:
            raise ValueError(f"invalid tensor name {name!r}")
        value = tensors[name]
        if isinstance(value, tuple):
            dtype, shape, data = value
            shape = tuple(int(d) for d in shape)
            if name in dtypes and dtypes[name] != dtype:
                raise ValueError(f"tensor '{name}': raw {dtype} data but dtypes asks for {dtypes[name]}")
            if dtype not in DTYPE_SIZES:
                raise ValueError(f"tensor '{name}': unsupported dtype {dtype!r} (supported: F32, F16, BF16)")
            data = bytes(data)
        else:
            dtype = dtypes.get(name, "F32")
            if dtype not in DTYPE_SIZES:
                raise ValueError(f"tensor '{name}': unsupported dtype {dtype!r} (supported: F32, F16, BF16)")
            array = np.asarray(value)
            shape = tuple(int(d) for d in array.shape)
            data = encode(array, dtype)
        expected = math.prod(shape) * DTYPE_SIZES[dtype]
        if len(data) != expected:
            raise ValueError(f"tensor '{name}' has {len(data)} bytes, its shape {list(shape)} and dtype "
                             f"{dtype} need {expected}")
        header[name] = {"dtype": dtype, "shape": list(shape), "data_offsets": [offset, offset + expected]}
        chunks.append(data)
        offset += expected
    text = json.dumps(header, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    text += b" " * ((8 - len(text) % 8) % 8)
    return struct.pack("<Q", len(text)) + text + b"".join(chunks)


def write_file_atomically(path, contents: bytes) -> None:
    """Writes a temporary file in the destination's directory, then renames it over ``path``."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    fd, temporary = tempfile.mkstemp(prefix=os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(contents)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


def write_safetensors(path, tensors: Mapping[str, TensorValue], metadata: Optional[Mapping[str, str]] = None,
                      dtypes: Optional[Mapping[str, str]] = None) -> None:
    """Writes a safetensors file atomically: tensors in name order, header padded with spaces to a
    multiple of 8 bytes. See serialize_safetensors for the accepted values."""
    write_file_atomically(path, serialize_safetensors(tensors, metadata, dtypes))
