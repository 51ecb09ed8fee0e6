#!/usr/bin/env python3
"""Writes the object files of this folder: valid_* files that must load (tests/object_test.cpp
checks their counts) and hostile ones, each with the fragment of the error it must raise, in
cases.json. Standard library only.

    /usr/bin/python3 tests/hostile/objects/make_hostile_objects.py     # rewrites the folder in place
"""
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

VERTEX_XYZ = "property float x\nproperty float y\nproperty float z\n"
FACE_LIST = "element face {faces}\nproperty list uchar int vertex_indices\n"


def ply_header(fmt, vertices, faces=None, vertex_properties=VERTEX_XYZ, face_list=FACE_LIST):
    text = f"ply\nformat {fmt} 1.0\ncomment made by make_hostile_objects.py\nelement vertex {vertices}\n{vertex_properties}"
    if faces is not None:
        text += face_list.format(faces=faces)
    return (text + "end_header\n").encode()


def ascii_ply(vertices, faces=(), **header):
    body = "".join(" ".join(str(c) for c in v) + "\n" for v in vertices)
    body += "".join(f"{len(f)} " + " ".join(str(i) for i in f) + "\n" for f in faces)
    return ply_header("ascii", len(vertices), len(faces) if faces else None, **header) + body.encode()


def binary_ply(vertices, faces=(), endian="<", coordinate="f", **header):
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    body = b"".join(struct.pack(endian + coordinate * 3, *v) for v in vertices)
    body += b"".join(struct.pack(f"{endian}B{len(f)}i", len(f), *f) for f in faces)
    return ply_header(fmt, len(vertices), len(faces) if faces else None, **header) + body


def obj(vertices, faces=(), extra=""):
    text = "# made by make_hostile_objects.py\n"
    text += "".join("v " + " ".join(str(c) for c in v) + "\n" for v in vertices)
    text += extra
    text += "".join("f " + " ".join(str(i) for i in f) + "\n" for f in faces)
    return text.encode()


# A cube of side 10 cm centred on the origin: vertex bit 0 = +x, bit 1 = +y, bit 2 = +z; quads
# counter-clockwise seen from outside.
CUBE_VERTICES = [((i & 1) * 0.1 - 0.05, (i >> 1 & 1) * 0.1 - 0.05, (i >> 2 & 1) * 0.1 - 0.05) for i in range(8)]
CUBE_QUADS = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 4, 6, 2), (1, 3, 7, 5), (0, 1, 5, 4), (2, 6, 7, 3)]
TETRA_VERTICES = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1)]
TETRA_FACES = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
TRIANGLE = [(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0)]
TRIANGLE_BYTES = b"".join(struct.pack("<3f", *v) for v in TRIANGLE)


def cube_obj_with_normals():
    """Quads with a normal and texture coordinate per corner: assimp splits vertices by corner, the
    loader welds them back to 8."""
    normals = [(0, 0, -1), (0, 0, 1), (-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0)]
    extra = "".join(f"vn {n[0]} {n[1]} {n[2]}\n" for n in normals) + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    faces = [[f"{q[k] + 1}/{k + 1}/{n + 1}" for k in range(4)] for n, q in enumerate(CUBE_QUADS)]
    return obj(CUBE_VERTICES, faces, extra)


def points(count):
    """A deterministic spiral of points inside a 10 cm ball."""
    out = []
    for i in range(count):
        t = i / count
        out.append((round(0.1 * t * ((i * 7919) % 13 - 6) / 6, 6), round(0.1 * t - 0.05, 6), round(0.05 * ((i * 104729) % 11 - 5) / 5, 6)))
    return out


VALID = {
    "valid_cube_quads.obj": cube_obj_with_normals(),
    # Areas 1 : 3, apart in x (x < 0 is the small one): the area-weighting test.
    "valid_two_triangles.obj": obj([(-0.1, 0, 0), (-0.05, 0, 0), (-0.1, 0.1, 0), (0, 0, 0), (0.15, 0, 0), (0, 0.1, 0)],
                                   [(1, 2, 3), (4, 5, 6)]),
    "valid_tetra_ascii.ply": ascii_ply([v + (0.5, 0.5, 0.5, 200) for v in TETRA_VERTICES], TETRA_FACES,
                                       vertex_properties=VERTEX_XYZ + "property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"),
    "valid_tetra_binary.ply": binary_ply(TETRA_VERTICES, TETRA_FACES),
    "valid_cube_quads_big_endian.ply": binary_ply(CUBE_VERTICES, CUBE_QUADS, endian=">"),
    "valid_points.ply": ascii_ply(points(100)),
    "valid_points_double.ply": binary_ply(points(50), coordinate="d",
                                          vertex_properties="property double x\nproperty double y\nproperty double z\n"),
    "valid_points.obj": obj(points(30)),
    "valid_tetra_crlf.ply": ascii_ply(TETRA_VERTICES, TETRA_FACES).replace(b"\n", b"\r\n"),
    "valid_lines_only.obj": obj(TRIANGLE, extra="l 1 2\nl 2 3\n"),
    "valid_triangle_and_line.obj": obj(TRIANGLE + [(0.0, 0.0, 0.1)], [(1, 2, 3)], extra="l 1 4\n"),
    # A cube of side 1 m: larger than the BPS ball, and warned about.
    "valid_one_metre_cube.obj": obj([tuple(c * 10 for c in v) for v in CUBE_VERTICES], [tuple(i + 1 for i in q) for q in CUBE_QUADS]),
}

CASES = {
    "empty.obj": (b"", "the file is empty"),
    "too_small.obj": (b"v 1 2 3\n", "cannot parse it as OBJ: OBJ-file is too small"),
    "comments_only.obj": (b"# a comment\n# and another one, and nothing else\n", "the file has no vertices"),
    "unsupported.stl": (b"solid x\nendsolid x\n", "unsupported object format '.stl'; toho reads .obj and .ply"),
    "no_extension": (b"v 0 0 0\n", "unsupported object format (no extension)"),
    "nan_vertex.obj": (obj([(0, 0, 0), (0.1, 0, 0), ("nan", 0.1, 0)], [(1, 2, 3)]),
                       "vertex 2 is (nan, 0.100000001, 0); every coordinate must be finite"),
    "overflow_vertex.ply": (ascii_ply([(0, 0, 0), ("1e39", 0, 0), (0, 1, 0)], [(0, 1, 2)]),
                            "vertex 1 is (inf, 0, 0); every coordinate must be finite"),
    "nan_vertex_binary.ply": (binary_ply([(float("nan"), 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2)]),
                              "vertex 0 is (nan, 0, 0); every coordinate must be finite"),
    "index_out_of_range.obj": (obj(TRIANGLE, [(1, 2, 7)]), "cannot parse it as OBJ: OBJ: vertex index out of range"),
    "negative_index_out_of_range.obj": (obj(TRIANGLE, [(1, 2, -9)]), "OBJ: vertex index out of range"),
    # One polygon of 1025 vertices: assimp's triangulation is quadratic in a polygon's size
    # (100,000 vertices: no answer in minutes), so faces are counted before it runs.
    "huge_polygon.obj": (obj([(math.cos(i / 163.0), math.sin(i / 163.0), 0.0) for i in range(1025)],
                             [tuple(range(1, 1026))]),
                         "line 1027: a face of 1025 vertices, over the limit of 1024 per polygon"),
    "zero_index.obj": (obj(TRIANGLE, [(1, 2, 0)]), "OBJ: Invalid face index"),
    "faces_without_vertices.obj": (b"# faces and no vertices\nf 1 2 3\nf 3 2 1\n", "OBJ: vertex index out of range"),
    "index_out_of_range.ply": (ascii_ply(TRIANGLE + [(1, 1, 0)], [(0, 1, 9)]), "face 0 uses vertex 9, but the file has 4 vertices"),
    "negative_index.ply": (ascii_ply(TRIANGLE, [(0, 1, -1)]), "face 0 uses vertex 4294967295, but the file has 3 vertices"),
    "empty_face.ply": (ascii_ply(TRIANGLE, [(), (0, 1, 2)]), "face 0 lists no vertices"),
    "collinear.obj": (obj([(0, 0, 0), (1, 0, 0), (2, 0, 0)], [(1, 2, 3)]), "its 1 triangle has zero total area"),
    "one_point_quads.ply": (ascii_ply([(0.1, 0.1, 0.1)] * 4, [(0, 1, 2, 3), (3, 2, 1, 0)]), "its 4 triangles have zero total area"),
    "no_vertices.ply": (ply_header("ascii", 0), "the file has no vertices (PLY element vertex 0)"),
    "no_vertex_element.ply": (b"ply\nformat ascii 1.0\nelement point 1\nproperty float x\nend_header\n1\n",
                              "the PLY header declares no 'vertex' element"),
    "missing_x.ply": (ply_header("ascii", 3, vertex_properties="property float y\nproperty float z\n") + b"0 0\n1 0\n0 1\n",
                      "the PLY 'vertex' element has no 'x' property"),
    "unknown_property_type.ply": (ply_header("ascii", 1, vertex_properties=VERTEX_XYZ + "property float128 w\n") + b"0 0 0 0\n",
                                  "PLY property 'w' has type 'float128', not a PLY type"),
    "negative_count.ply": (ply_header("ascii", -3) + b"0 0 0\n", "PLY element 'vertex' has count '-3', not a non-negative integer"),
    # Assimp sizes its buffers from the declared counts: these had the process killed for memory.
    "huge_vertex_count.ply": (ply_header("ascii", 2000000000) + b"0 0 0\n",
                              "the data ends before 'vertex' element 1 of 2000000000 (a truncated or corrupt file)"),
    "huge_face_count.ply": (ply_header("binary_little_endian", 3, 1 << 40) + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0),
                            "the data ends inside 'face' element 0 of 1099511627776 (a truncated or corrupt file)"),
    "huge_list_count_binary.ply": (ply_header("binary_little_endian", 3, 1, face_list=FACE_LIST.replace("uchar", "uint"))
                                   + TRIANGLE_BYTES + struct.pack("<I3i", 4000000000, 0, 1, 2),
                                   "'face' element 0 of 1 lists 4000000000 values for 'vertex_indices', past the end of the file"),
    # Assimp loops for as long as an ASCII list count says, whatever its line holds.
    "huge_list_count.ply": (ascii_ply(TRIANGLE).replace(b"end_header\n", b"element face 1\nproperty list uchar int vertex_indices\nend_header\n")
                            + b"32147483647 0 1 2\n",
                            "'face' element 0 of 1 lists 32147483647 values for 'vertex_indices', but its line has 3 more"),
    "negative_list_count.ply": (ascii_ply(TRIANGLE).replace(b"end_header\n", b"element face 1\nproperty list uchar int vertex_indices\nend_header\n")
                                + b"-1 0 1 2\n", "'face' element 0 of 1 has list count '-1' for 'vertex_indices', not a non-negative integer"),
    "negative_list_count_binary.ply": (ply_header("binary_little_endian", 3, 1, face_list=FACE_LIST.replace("uchar", "int"))
                                       + TRIANGLE_BYTES + struct.pack("<i3i", -1, 0, 1, 2), "'face' element 0 of 1 has a negative list count for 'vertex_indices'"),
    "float_list_count.ply": (binary_ply(TRIANGLE, [(0, 1, 2)], face_list=FACE_LIST.replace("uchar", "float")),
                             "PLY list 'vertex_indices' has count type 'float', not an integer type"),
    "truncated_ascii.ply": (ascii_ply(TRIANGLE * 3)[:-20],
                            "the line of 'vertex' element 7 of 9 ends after 1 value, before its 'y' (a truncated or corrupt file)"),
    "truncated_ascii_lines.ply": (ascii_ply(TRIANGLE * 3)[:-12], "the data ends before 'vertex' element 8 of 9"),
    "truncated_binary.ply": (binary_ply(TRIANGLE * 2)[:-5], "the data ends inside 'vertex' element 5 of 6 (a truncated or corrupt file)"),
    # Assimp 5.2 loops forever on this one: the header check stops it first.
    "truncated_header.ply": (ply_header("ascii", 3)[:40], "the PLY header has no end_header line (a truncated or corrupt file)"),
    "unknown_header_line.ply": (ply_header("ascii", 3).replace(b"end_header", b"vertex_count 3\nend_header") + b"0 0 0\n" * 3,
                                "PLY header line 'vertex_count 3': not format, element, property, comment, obj_info or end_header"),
    "bad_format.ply": (ply_header("ascii", 1).replace(b"format ascii", b"format text") + b"0 0 0\n",
                       "PLY header line 'format text 1.0': the format must be ascii, binary_little_endian or binary_big_endian"),
    "bad_magic.ply": (b"plx\nformat ascii 1.0\nelement vertex 1\n" + VERTEX_XYZ.encode() + b"end_header\n0 0 0\n",
                      "cannot parse it as PLY: Invalid .ply file: Incorrect magic number"),
}


def main():
    for name in os.listdir(HERE):
        if name.endswith((".obj", ".ply", ".stl")) or name == "no_extension":
            os.remove(os.path.join(HERE, name))
    for name, data in VALID.items():
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(data)
    for name, (data, _) in CASES.items():
        with open(os.path.join(HERE, name), "wb") as f:
            f.write(data)
    with open(os.path.join(HERE, "cases.json"), "w") as f:
        json.dump({name: message for name, (_, message) in sorted(CASES.items())}, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
