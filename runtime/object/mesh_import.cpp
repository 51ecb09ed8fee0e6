#include "runtime/object/mesh_import.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>

#include <cmath>
#include <cstring>
#include <unordered_map>

#include "runtime/object/object_checks.hpp"
#include "toho/error.hpp"

namespace toho::object {
namespace {

// ReadFileFromMemory serves the given bytes itself and passes every other name (an OBJ's
// mtllib, say) to this handler: the import then reads nothing but those bytes. Materials do not
// matter here, and a missing .mtl is only a log line to assimp.
class NoFileAccess : public Assimp::IOSystem {
 public:
  bool Exists(const char*) const override { return false; }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char*, const char*) override { return nullptr; }
  void Close(Assimp::IOStream*) override {}
};

std::string mesh_label(const aiScene& scene, unsigned m) {
  if (scene.mNumMeshes == 1) return "";
  const aiString& name = scene.mMeshes[m]->mName;
  return " of mesh " + std::to_string(m) + (name.length > 0 ? " ('" + std::string(name.C_Str()) + "')" : std::string());
}

// Assimp's message on one line, as every toho::Error is.
std::string one_line(const char* message) {
  std::string text = message != nullptr && *message != '\0' ? message : "assimp gave no reason";
  for (char& c : text)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

std::string vertex_phrase(size_t n) { return std::to_string(n) + (n == 1 ? " vertex" : " vertices"); }

// Before any post-processing step runs: assimp's triangulator reads the vertices a face names
// without checking them and aborts (ai_assert, on in Debian's build) on a face of no vertices.
void check_raw_meshes(const std::string& where, const aiScene& scene) {
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh* mesh = scene.mMeshes[m];
    if (mesh == nullptr || (mesh->mNumVertices > 0 && mesh->mVertices == nullptr) ||
        (mesh->mNumFaces > 0 && mesh->mFaces == nullptr))
      throw Error(where + ": assimp returned an incomplete mesh " + std::to_string(m));
    const std::string label = mesh_label(scene, m);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices == 0) throw Error(where + ": face " + std::to_string(f) + label + " lists no vertices");
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices)
          throw Error(where + ": face " + std::to_string(f) + label + " uses vertex " +
                      std::to_string(face.mIndices[k]) + ", but the " + (label.empty() ? "file" : "mesh") + " has " +
                      vertex_phrase(mesh->mNumVertices));
    }
    // Vertex indices as assimp numbers them: the file's order for a PLY or a point cloud, the
    // order the faces use them for an OBJ; the coordinates in the message find the line.
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) continue;
      throw Error(where + ": vertex " + std::to_string(v) + label + " is " + format_point(p.x, p.y, p.z) +
                  "; every coordinate must be finite");
    }
  }
}

// Assimp's OBJ reader sets a mesh's primitive types from its group, not from its faces; the
// triangulator trusts them and would skip a polygon in a mesh marked "triangles".
void set_primitive_types_from_faces(const aiScene& scene) {
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    aiMesh* mesh = const_cast<aiMesh*>(scene.mMeshes[m]);  // the importer owns a mutable scene
    unsigned types = mesh->mNumFaces == 0 ? unsigned(aiPrimitiveType_POINT) : 0u;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const unsigned n = mesh->mFaces[f].mNumIndices;
      const aiPrimitiveType type = n == 1   ? aiPrimitiveType_POINT
                                   : n == 2 ? aiPrimitiveType_LINE
                                   : n == 3 ? aiPrimitiveType_TRIANGLE
                                            : aiPrimitiveType_POLYGON;
      types |= unsigned(type);
    }
    mesh->mPrimitiveTypes = types;
  }
}

struct PositionKey {
  uint32_t x, y, z;
  bool operator==(const PositionKey&) const = default;
};
struct PositionHash {
  size_t operator()(const PositionKey& k) const {
    uint64_t h = (uint64_t(k.x) << 32 | k.y) * 0x9E3779B97F4A7C15ull;
    h ^= (h >> 29) ^ (uint64_t(k.z) * 0xBF58476D1CE4E5B9ull);
    return size_t(h ^ (h >> 32));
  }
};

uint32_t float_bits(float value) {
  if (value == 0.0f) value = 0.0f;  // -0 and +0 are the same position
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

// One vertex per distinct position, in order of first appearance: an OBJ has one assimp vertex
// per face corner, and normals or texture coordinates split a PLY's vertices too.
void weld_by_position(std::vector<float>& vertices, std::vector<uint32_t>& triangles) {
  std::unordered_map<PositionKey, uint32_t, PositionHash> index_of;
  index_of.reserve(vertices.size() / 3);
  std::vector<uint32_t> remap(vertices.size() / 3);
  std::vector<float> welded;
  welded.reserve(vertices.size());
  for (size_t v = 0; v < remap.size(); ++v) {
    const PositionKey key{float_bits(vertices[3 * v]), float_bits(vertices[3 * v + 1]),
                          float_bits(vertices[3 * v + 2])};
    const auto [entry, inserted] = index_of.try_emplace(key, uint32_t(welded.size() / 3));
    if (inserted) welded.insert(welded.end(), {vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]});
    remap[v] = entry->second;
  }
  for (uint32_t& index : triangles) index = remap[index];
  vertices = std::move(welded);
}

}  // namespace

ImportedGeometry import_object_file(const std::string& where, std::span<const std::byte> file,
                                    ObjectFileFormat format) {
  Assimp::Importer importer;
  importer.SetIOHandler(new NoFileAccess);  // the importer owns and deletes it
  const char* hint = format == ObjectFileFormat::obj ? "obj" : "ply";
  const aiScene* scene = importer.ReadFileFromMemory(file.data(), file.size(), 0, hint);
  const std::string kind = format == ObjectFileFormat::obj ? "OBJ" : "PLY";
  if (scene == nullptr)
    throw Error(where + ": cannot parse it as " + kind + ": " + one_line(importer.GetErrorString()));
  check_raw_meshes(where, *scene);
  set_primitive_types_from_faces(*scene);
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate);
  if (scene == nullptr) throw Error(where + ": cannot triangulate its faces: " + one_line(importer.GetErrorString()));

  // Every mesh a node holds, in the node's frame (OBJ and PLY give identity transforms).
  ImportedGeometry geometry;
  size_t points = 0, lines = 0, faces = 0;
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> pending;
  if (scene->mRootNode != nullptr) pending.emplace_back(scene->mRootNode, scene->mRootNode->mTransformation);
  while (!pending.empty()) {
    const auto [node, transform] = pending.back();
    pending.pop_back();
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      pending.emplace_back(node->mChildren[c], transform * node->mChildren[c]->mTransformation);
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      if (node->mMeshes[i] >= scene->mNumMeshes)
        throw Error(where + ": assimp returned a node with no mesh " + std::to_string(node->mMeshes[i]));
      const aiMesh& mesh = *scene->mMeshes[node->mMeshes[i]];
      const size_t first = geometry.vertices.size() / 3;
      if (first + mesh.mNumVertices > UINT32_MAX) throw Error(where + ": more than 2^32 vertices");
      for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
        const aiVector3D p = transform * mesh.mVertices[v];
        geometry.vertices.insert(geometry.vertices.end(), {p.x, p.y, p.z});
      }
      faces += mesh.mNumFaces;
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices == 1)
          ++points;
        else if (face.mNumIndices == 2)
          ++lines;
        else if (face.mNumIndices == 3)
          for (unsigned k = 0; k < 3; ++k) geometry.triangles.push_back(uint32_t(first + face.mIndices[k]));
        else
          throw Error(where + ": assimp left a face of " + std::to_string(face.mNumIndices) +
                      " vertices untriangulated");
      }
    }
  }

  if (points + lines > 0) {
    const std::string ignored = std::to_string(lines) + (lines == 1 ? " line" : " lines") + " and " +
                                std::to_string(points) + (points == 1 ? " point primitive" : " point primitives");
    geometry.notes.push_back(geometry.triangles.empty()
                                 ? where + ": has " + ignored +
                                       " and no triangles; it is read as a point cloud of its vertices"
                                 : where + ": its " + ignored + " are not surface and were ignored");
  }
  // A file with faces has its vertices repeated per corner (OBJ); a plain point list keeps
  // every point it gives.
  if (faces > 0) weld_by_position(geometry.vertices, geometry.triangles);
  return geometry;
}

}  // namespace toho::object
