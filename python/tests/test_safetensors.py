import json
import os
import struct
import tempfile
import unittest

try:
    from . import _paths
except ImportError:  # run as a plain script directory
    import _paths

if _paths.HAVE_NUMPY:
    import numpy as np
    from toho_ref import safetensors_io as st


def blob(header, data: bytes = b"", length=None) -> bytes:
    """A file image from a header (dict -> JSON, or raw bytes) and data, by hand."""
    text = header if isinstance(header, bytes) else json.dumps(header).encode()
    n = len(text) if length is None else length
    return struct.pack("<Q", n) + text + data


def entry(dtype="F32", shape=(1,), offsets=(0, 4)):
    return {"dtype": dtype, "shape": list(shape), "data_offsets": list(offsets)}


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
class RoundTrip(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "t.safetensors")

    def tearDown(self):
        self.dir.cleanup()

    def test_all_dtypes(self):
        rs = np.random.RandomState(0)
        tensors = {
            "b.f32": rs.standard_normal((3, 4)).astype(np.float32),
            "a.f16": rs.standard_normal((5,)).astype(np.float32),
            "c.bf16": rs.standard_normal((2, 2, 2)).astype(np.float32),
            "d.scalar": np.array(3.5, dtype=np.float32),
            "e.empty": np.zeros((0, 3), dtype=np.float32),
        }
        dtypes = {"a.f16": "F16", "c.bf16": "BF16"}
        st.write_safetensors(self.path, tensors, {"toho": "{}", "x": "y"}, dtypes)
        got, meta, raw = st.read_safetensors(self.path)
        self.assertEqual(meta, {"toho": "{}", "x": "y"})
        self.assertEqual(sorted(got), sorted(tensors))
        for name, value in got.items():
            self.assertEqual(value.dtype, np.float32)
            self.assertEqual(value.shape, tensors[name].shape)
            self.assertEqual(raw[name][0], dtypes.get(name, "F32"))
            self.assertEqual(raw[name][1], tensors[name].shape)
        np.testing.assert_array_equal(got["b.f32"], tensors["b.f32"])
        np.testing.assert_array_equal(got["a.f16"], tensors["a.f16"].astype(np.float16).astype(np.float32))
        np.testing.assert_allclose(got["c.bf16"], tensors["c.bf16"], rtol=2 ** -8)
        # Writing what was read gives the same file.
        again = os.path.join(self.dir.name, "u.safetensors")
        st.write_safetensors(again, got, meta, {k: raw[k][0] for k in raw})
        with open(self.path, "rb") as f1, open(again, "rb") as f2:
            self.assertEqual(f1.read(), f2.read())

    def test_layout(self):
        tensors = {n: np.full((2,), i, dtype=np.float32) for i, n in enumerate(["z", "a", "m", "b.c"])}
        data = st.serialize_safetensors(tensors, {"k": "v"})
        (n,) = struct.unpack("<Q", data[:8])
        self.assertEqual(n % 8, 0)
        text = data[8:8 + n].decode()
        self.assertEqual(text, text.rstrip(" ") + " " * (len(text) - len(text.rstrip(" "))))
        header = json.loads(text)
        names = sorted(k for k in header if k != "__metadata__")
        offsets = [header[k]["data_offsets"] for k in names]
        self.assertEqual(offsets, [[0, 8], [8, 16], [16, 24], [24, 32]])  # name order
        self.assertEqual(len(data), 8 + n + 32)

    def test_raw_values_are_written_byte_for_byte(self):
        nan_payload = struct.pack("<H", 0x7F81)  # a signalling BF16 NaN
        raw = {"x": ("BF16", (1,), nan_payload), "y": ("F16", (2,), b"\x01\x7c\x00\x80")}
        st.write_safetensors(self.path, raw, {})
        _, meta, got = st.read_safetensors(self.path)
        self.assertEqual(got, raw)
        self.assertEqual(meta, {})

    def test_bf16_rounding(self):
        bits = np.array([
            0x3F800000,  # 1.0 -> 0x3F80
            0x3F808000,  # tie, even below -> 0x3F80
            0x3F818000,  # tie, odd below -> 0x3F82
            0x3F808001,  # just above the tie -> 0x3F81
            0x3F807FFF,  # just below the tie -> 0x3F80
            0xBF808001,  # negative -> 0xBF81
            0x7F7FFFFF,  # float max rounds to +inf
            0x7F800000,  # +inf
            0xFF800000,  # -inf
            0x00000001,  # smallest subnormal -> 0
            0x80000000,  # -0
            0x7FC00000,  # quiet NaN
            0x7F800001,  # signalling NaN stays a NaN
        ], dtype=np.uint32)
        expected = [0x3F80, 0x3F80, 0x3F82, 0x3F81, 0x3F80, 0xBF81, 0x7F80, 0x7F80, 0xFF80, 0x0000, 0x8000, 0x7FC0, 0x7FC0]
        got = st.f32_to_bf16_bits(bits.view(np.float32))
        self.assertEqual([int(v) for v in got], expected)
        back = st.bf16_bits_to_f32(got)
        self.assertTrue(np.isnan(back[-1]) and np.isnan(back[-2]))
        self.assertEqual(float(back[2]), 1.0 + 2 ** -6)
        # Through a file.
        st.write_safetensors(self.path, {"x": bits.view(np.float32)}, {}, {"x": "BF16"})
        _, _, raw = st.read_safetensors(self.path)
        self.assertEqual(raw["x"][2], np.array(expected, dtype="<u2").tobytes())

    def test_f16_rounding(self):
        values = np.array([1.0 + 2 ** -11, 1.0 + 3 * 2 ** -11, 65520.0, 2 ** -25, 1e-7], dtype=np.float32)
        st.write_safetensors(self.path, {"x": values}, {}, {"x": "F16"})
        got, _, raw = st.read_safetensors(self.path)
        self.assertEqual([float(v) for v in got["x"][:2]], [1.0, 1.0 + 2 ** -9])
        self.assertTrue(np.isinf(got["x"][2]))
        self.assertEqual(raw["x"][2][:4], struct.pack("<HH", 0x3C00, 0x3C02))

    def test_atomic_write_leaves_no_temporary(self):
        st.write_safetensors(self.path, {"x": np.ones(3, np.float32)}, {})
        st.write_safetensors(self.path, {"y": np.ones(2, np.float32)}, {})
        self.assertEqual(os.listdir(self.dir.name), ["t.safetensors"])
        got, _, _ = st.read_safetensors(self.path)
        self.assertEqual(list(got), ["y"])
        with self.assertRaises(ValueError):
            st.write_safetensors(self.path, {"x": np.ones(3, np.float32)}, {}, {"x": "I32"})
        self.assertEqual(os.listdir(self.dir.name), ["t.safetensors"])

    def test_writer_rejects(self):
        ones = np.ones(2, np.float32)
        for tensors, meta, dtypes, word in [
            ({"__metadata__": ones}, {}, None, "__metadata__"),
            ({"": ones}, {}, None, "name"),
            ({"x": ones}, {"k": 1}, None, "'k'"),
            ({"x": ones}, {}, {"x": "F64"}, "F64"),
            ({"x": ones}, {}, {"y": "F16"}, "y"),
            ({"x": ("F32", (3,), b"\0" * 8)}, {}, None, "'x'"),
        ]:
            with self.assertRaises(ValueError) as cm:
                st.serialize_safetensors(tensors, meta, dtypes)
            self.assertIn(word, str(cm.exception))


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
class HostileFiles(unittest.TestCase):
    """Every case docs/WEIGHTS.md says readers reject, written by hand."""

    def rejects(self, data: bytes, *words):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "bad.safetensors")
            with open(path, "wb") as f:
                f.write(data)
            with self.assertRaises(ValueError) as cm:
                st.read_safetensors(path)
        message = str(cm.exception)
        self.assertIn("bad.safetensors", message)
        for word in words:
            self.assertIn(word, message)
        return message

    def test_good_file_by_hand_is_accepted(self):
        data = blob({"__metadata__": {"a": "b"}, "x": entry(), "y": entry("F16", (2,), (4, 8))}, b"\0" * 8)
        tensors, meta, _ = st.parse_safetensors_bytes(data)
        self.assertEqual(meta, {"a": "b"})
        self.assertEqual(sorted(tensors), ["x", "y"])
        # No metadata, no tensors, no data: an empty (but valid) file.
        self.assertEqual(st.parse_safetensors_bytes(blob({}))[0], {})

    def test_short_file(self):
        for n in range(8):
            self.rejects(b"\x01" * n, "too short")

    def test_header_length_over_limit(self):
        self.rejects(struct.pack("<Q", (100 << 20) + 1) + b"{}", "100 MB")
        self.rejects(struct.pack("<Q", 2 ** 64 - 1) + b"{}", "100 MB")

    def test_header_past_end_of_file(self):
        self.rejects(blob({"x": entry()}, b"\0" * 4, length=1000), "past the end")

    def test_header_not_json(self):
        self.rejects(blob(b"{not json}"), "not valid JSON")
        self.rejects(blob(b'{"x": '), "not valid JSON")
        self.rejects(blob(b"\xff\xfe{}"), "UTF-8")
        self.rejects(blob(b'{"x": {"dtype": "F32", "shape": [NaN], "data_offsets": [0, 4]}}', b"\0" * 4), "JSON")

    def test_header_not_object(self):
        self.rejects(blob(b"[1, 2]"), "not a JSON object")
        self.rejects(blob(b'"text"'), "not a JSON object")
        self.rejects(blob(b""), "JSON")

    def test_duplicate_names(self):
        text = b'{"x": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]}, ' \
               b'"x": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}}'
        self.rejects(blob(text, b"\0" * 8), "'x'", "twice")
        text = b'{"x": {"dtype": "F32", "dtype": "F32", "shape": [1], "data_offsets": [0, 4]}}'
        self.rejects(blob(text, b"\0" * 4), "'dtype'", "twice")

    def test_entry_not_object(self):
        self.rejects(blob({"x": [1, 2]}), "'x'", "not an object")

    def test_dtype_missing_or_not_string(self):
        self.rejects(blob({"x": {"shape": [1], "data_offsets": [0, 4]}}, b"\0" * 4), "'x'", "dtype")
        self.rejects(blob({"x": {"dtype": 4, "shape": [1], "data_offsets": [0, 4]}}, b"\0" * 4), "'x'", "dtype")

    def test_unsupported_dtype(self):
        for dtype in ("F64", "I32", "U8", "f32", "BOOL", ""):
            self.rejects(blob({"x": entry(dtype)}, b"\0" * 4), "'x'", "unsupported dtype")

    def test_bad_shape(self):
        for shape in ([1.0], [-1], [True], ["1"], None, 4, [[1]]):
            e = {"dtype": "F32", "shape": shape, "data_offsets": [0, 4]}
            if shape is None:
                del e["shape"]
            self.rejects(blob({"x": e}, b"\0" * 4), "'x'", "shape")

    def test_bad_offsets(self):
        for offsets in ([0], [0, 4, 8], [0.0, 4], [-4, 0], [0, True], None, "0,4", [0, "4"]):
            e = {"dtype": "F32", "shape": [1], "data_offsets": offsets}
            if offsets is None:
                del e["data_offsets"]
            self.rejects(blob({"x": e}, b"\0" * 4), "'x'", "data_offsets")

    def test_offsets_reversed(self):
        self.rejects(blob({"x": entry("F32", (0,), (4, 0))}, b"\0" * 4), "'x'", "end before")

    def test_unknown_entry_field(self):
        e = entry()
        e["extra"] = 1
        self.rejects(blob({"x": e}, b"\0" * 4), "'x'", "extra")

    def test_size_mismatch(self):
        self.rejects(blob({"x": entry("F32", (2,), (0, 4))}, b"\0" * 4), "'x'", "needs 8 bytes")
        self.rejects(blob({"x": entry("F16", (2, 2), (0, 16))}, b"\0" * 16), "'x'", "needs 8 bytes")
        self.rejects(blob({"x": entry("BF16", (3,), (0, 4))}, b"\0" * 4), "'x'", "needs 6 bytes")

    def test_offsets_past_data(self):
        self.rejects(blob({"x": entry("F32", (2,), (0, 8))}, b"\0" * 4), "'x'", "data section has 4")
        self.rejects(blob({"x": entry(), "y": entry("F32", (1,), (4, 8))}, b"\0" * 6), "'y'", "truncated")

    def test_overlap(self):
        self.rejects(blob({"x": entry("F32", (2,), (0, 8)), "y": entry("F32", (1,), (4, 8))}, b"\0" * 8),
                     "overlaps")
        self.rejects(blob({"x": entry(), "y": entry()}, b"\0" * 4), "overlaps")

    def test_hole(self):
        self.rejects(blob({"x": entry(), "y": entry("F32", (1,), (8, 12))}, b"\0" * 12),
                     "bytes 4..8", "'y'")
        self.rejects(blob({"x": entry("F32", (1,), (4, 8))}, b"\0" * 8), "bytes 0..4", "'x'")

    def test_data_past_last_tensor(self):
        self.rejects(blob({"x": entry()}, b"\0" * 5), "data section has 5", "cover 4")
        self.rejects(blob({}, b"\0" * 4), "data section has 4")

    def test_bad_metadata(self):
        self.rejects(blob({"__metadata__": ["a"]}), "__metadata__", "not an object")
        self.rejects(blob({"__metadata__": {"toho": 1}}), "__metadata__", "'toho'")
        self.rejects(blob({"__metadata__": {"toho": None}}), "__metadata__", "'toho'")


HOSTILE_DIR = os.path.join(_paths.REPO_DIR, "tests", "hostile")


@unittest.skipUnless(_paths.HAVE_NUMPY, "python3-numpy not installed")
@unittest.skipUnless(os.path.isfile(os.path.join(HOSTILE_DIR, "cases.json")), "no tests/hostile corpus")
class HostileCorpus(unittest.TestCase):
    """The C++ engine's hostile corpus (tests/hostile): python rejects every file too."""

    def test_every_file_is_rejected(self):
        from toho_ref import manifest as mf

        with open(os.path.join(HOSTILE_DIR, "cases.json")) as f:
            cases = json.load(f)
        self.assertGreater(len(cases), 10)
        for name in sorted(cases):
            with self.subTest(file=name):
                path = os.path.join(HOSTILE_DIR, name)
                with self.assertRaises(ValueError) as cm:
                    tensors, meta, _ = st.read_safetensors(path)
                    # Container-valid files carry a bad manifest (or none).
                    if mf.METADATA_KEY not in meta:
                        raise ValueError("no TOHO manifest")
                    m = mf.Manifest.from_json(meta[mf.METADATA_KEY])
                    mf.validate_tensors(m, tensors)
                # For the same reason as C++ (cases.json holds a fragment of its message); the
                # fragments name fields the same way, not always in the same words.
                self.assertIn(cases[name].lower(), str(cm.exception).lower())


if __name__ == "__main__":
    unittest.main()
