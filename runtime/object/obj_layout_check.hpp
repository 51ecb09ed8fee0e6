#pragma once
// An OBJ file's faces checked before assimp sees it: assimp 5.2 triangulates one polygon in
// time quadratic in its vertices (a single face of 100,000 vertices had no answer in minutes).
// Only the `f` lines are walked, one pass over the bytes; parsing is assimp's.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace toho::object {

// More than any object mesh needs (faces are triangles or quads; a cap or a cylinder end is a
// few dozen), and small enough that triangulating a file of such faces stays linear.
inline constexpr uint32_t kMaxObjPolygonVertices = 1024;

// Throws toho::Error("<where>: line N: a face of V vertices, over the ... limit") for the first
// face line with more than kMaxObjPolygonVertices references.
void check_obj_layout(const std::string& where, std::span<const std::byte> file);

}  // namespace toho::object
