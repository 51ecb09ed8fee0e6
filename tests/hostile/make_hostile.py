#!/usr/bin/env python3
"""Writes the hostile safetensors corpus of this folder and cases.json, the error each file must
raise. Standard library only. The C++ tests (tests/weights_hostile_test.cpp) check every case;
the fuzzer (tests/fuzz/) starts from these files.

    python3 tests/hostile/make_hostile.py     # rewrites the corpus in place
"""
import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def image(header, data=b"", header_length=None):
    text = header if isinstance(header, (bytes, bytearray)) else json.dumps(header).encode()
    length = len(text) if header_length is None else header_length
    return struct.pack("<Q", length) + text + data


def entry(dtype, shape, begin, end):
    return {"dtype": dtype, "shape": shape, "data_offsets": [begin, end]}


F32x2 = entry("F32", [2], 0, 8)

TINY_MANIFEST_BLEND_1E300 = {
    "format": "toho-weights", "version": 1, "provenance": "tests/hostile/make_hostile.py",
    "tasks": ["lift"], "goal_tasks": ["touch", "lift"],
    "body": {"joints": 55, "betas": 10},
    "object_sampler": {"latent_dim": 4, "hidden": 16},
    "goal_net": {"latent_dim": 4, "hidden": 16, "rh2obj_points": 99},
    "bps": {"points": 64, "radius": 0.15},
    "inbetween": {"hyper_hidden": 16, "hyper_res_blocks": 2, "layers": 2, "width": 16, "rank": 2,
                  "time_frequencies": 4, "contact_head": True, "contact_markers": 8, "blend_tau": 1e-300},
}

CASES = {
    "empty": (b"", "too short for a safetensors header"),
    "short": (b"\x08\x00\x00", "too short for a safetensors header"),
    "header_past_end": (image(b"{}", header_length=1000), "header length 1000 runs past the end of the file"),
    "header_over_limit": (image(b"{}", header_length=200 << 20), "over the 100 MB limit"),
    "header_length_max": (image(b"{}", header_length=(1 << 64) - 1), "over the 100 MB limit"),
    "invalid_json": (image(b'{"a": {"dtype": '), "header: not valid JSON"),
    # Bytes after the JSON value: nlohmann stopped at the NUL and took the valid prefix, which
    # python/toho_ref refuses; both refuse it now.
    "nul_after_header": (image(b'{"__metadata__": {"a": "b"}}\0garbage'), "header: not valid JSON: a NUL byte at offset 28"),
    "garbage_after_header": (image(b'{"__metadata__": {"a": "b"}} x'), "header: not valid JSON"),
    # Deep nesting: refused at parse time, before anything recursive (the serializer of an error
    # message) could overflow the stack.
    "deep_nesting": (image(b'{"a": ' + b"[" * 100000 + b"]" * 100000 + b"}"), "nested deeper than 64 levels"),
    "not_an_object": (image(b"[1, 2, 3]"), "header is not a JSON object"),
    "duplicate_names": (
        image(b'{"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]}, '
              b'"a": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}}', b"\0" * 8),
        "header names 'a' twice"),
    "offsets_out_of_bounds": (image({"a": entry("F32", [4], 0, 16)}, b"\0" * 8),
                              "data_offsets end at byte 16 but the data section has 8 bytes"),
    "offsets_huge": (image({"a": entry("F32", [1], 0, (1 << 64) - 1)}, b"\0" * 4), "data_offsets end at byte"),
    "offsets_reversed": (image({"a": entry("F32", [1], 8, 4)}, b"\0" * 8), "end before they begin"),
    "size_mismatch": (image({"a": entry("F32", [3], 0, 8)}, b"\0" * 8),
                      "shape x dtype needs 12 bytes, data_offsets give 8"),
    "shape_overflow": (image({"a": entry("F32", [1 << 40, 1 << 40], 0, 8)}, b"\0" * 8),
                       "needs more than 2^64 bytes"),
    "overlap": (image({"a": entry("F32", [2], 0, 8), "b": entry("F32", [2], 4, 12)}, b"\0" * 12),
                "overlaps the tensor before it"),
    "hole": (image({"a": entry("F32", [1], 0, 4), "b": entry("F32", [1], 8, 12)}, b"\0" * 12),
             "bytes 4..8 of the data section belong to no tensor"),
    "trailing_data": (image({"a": F32x2}, b"\0" * 12), "the data section has 12 bytes but the tensors cover 8"),
    "truncated_data": (image({"a": entry("F32", [4], 0, 16), "b": entry("F32", [2], 16, 24)}, b"\0" * 10),
                       "data_offsets end at byte 16 but the data section has 10 bytes"),
    "unsupported_dtype": (image({"a": entry("F64", [1], 0, 8)}, b"\0" * 8), "unsupported dtype F64"),
    "negative_shape": (image({"a": entry("F32", [-1], 0, 4)}, b"\0" * 4), "is not a non-negative integer"),
    "float_shape": (image({"a": entry("F32", [1.5], 0, 4)}, b"\0" * 4), "is not a non-negative integer"),
    "missing_dtype": (image({"a": {"shape": [1], "data_offsets": [0, 4]}}, b"\0" * 4), "'dtype' is missing"),
    "missing_offsets": (image({"a": {"dtype": "F32", "shape": [1]}}, b"\0" * 4), "'data_offsets' must be"),
    "unknown_field": (image({"a": dict(F32x2, extra=1)}, b"\0" * 8), "unknown field 'extra'"),
    "entry_not_object": (image({"a": [1, 2]}), "header entry is not an object"),
    "metadata_not_strings": (image({"__metadata__": {"toho": 5}}), "__metadata__ value 'toho' is not a string"),
    "no_manifest": (image({"a": F32x2}, b"\0" * 8), "no TOHO manifest"),
    "manifest_not_json": (image({"__metadata__": {"toho": "{oops"}, "a": F32x2}, b"\0" * 8),
                          "manifest: not valid JSON"),
    "manifest_wrong_format": (image({"__metadata__": {"toho": json.dumps({"format": "other"})}, "a": F32x2}, b"\0" * 8),
                              "manifest: format must be \"toho-weights\""),
    # Positive, but 0 in float32: the endpoint blend would divide by it.
    "blend_tau_underflow": (image({"__metadata__": {"toho": json.dumps(TINY_MANIFEST_BLEND_1E300)}, "a": F32x2},
                                  b"\0" * 8), "manifest: inbetween.blend_tau must be at least 0.0001"),
}


def main():
    for name in os.listdir(HERE):
        if name.endswith(".safetensors"):
            os.remove(os.path.join(HERE, name))
    table = {}
    for name, (contents, message) in sorted(CASES.items()):
        with open(os.path.join(HERE, name + ".safetensors"), "wb") as f:
            f.write(contents)
        table[name + ".safetensors"] = message
    with open(os.path.join(HERE, "cases.json"), "w") as f:
        json.dump(table, f, indent=2, sort_keys=True)
        f.write("\n")
    print(f"wrote {len(table)} hostile files to {HERE}")


if __name__ == "__main__":
    main()
