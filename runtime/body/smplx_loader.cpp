// SMPL-X release files (SMPLX_NEUTRAL/MALE/FEMALE.npz, v1.0 and v1.1) into a BodyModel.
// The joint regressor is folded at load: the engine needs J_regressor · v_template and
// J_regressor · shapedirs only, computed here once in double precision.
#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include "toho/body.hpp"
#include "toho/error.hpp"
#include "toho/npz.hpp"

namespace toho {
namespace {

// The largest array of a body file the loader inflates: SMPL-X v1.1's posedirs is 122 MB in
// float64. Past this a file is refused by its header, before a byte of it is inflated.
constexpr uint64_t kMaxMemberBytes = 512ull << 20;

std::string shape_text(const std::vector<uint64_t>& shape) {
  std::string text = "(";
  for (size_t i = 0; i < shape.size(); ++i) text += (i ? ", " : "") + std::to_string(shape[i]);
  return text + (shape.size() == 1 ? ",)" : ")");
}

class SmplxFile {
 public:
  explicit SmplxFile(const std::filesystem::path& path) : npz_(NpzReader::open(path)), file_(path.string()) {}

  // The member's header, after checking it exists with `rank` dimensions of which the given
  // ones (0 = any) match; `expected` is how the error shows the wanted shape.
  NpyHeader expect(const char* key, const std::vector<uint64_t>& dims, const std::string& expected) {
    if (!npz_.contains(key))
      throw Error(file_ + ": key '" + std::string(key) + "' is missing (a SMPL-X model file has it)");
    NpyHeader header = npz_.header(key);
    bool ok = header.shape.size() == dims.size();
    for (size_t i = 0; ok && i < dims.size(); ++i) ok = dims[i] == 0 || header.shape[i] == dims[i];
    if (!ok) {
      throw Error(file_ + ": key '" + std::string(key) + "' has shape " + shape_text(header.shape) + ", expected " +
                  expected);
    }
    return header;
  }

  std::vector<double> doubles(const char* key) { return npy_to_double(npz_.read(key, kMaxMemberBytes), where(key)); }
  std::vector<float> floats(const char* key) { return npy_to_float(npz_.read(key, kMaxMemberBytes), where(key)); }
  std::vector<int64_t> integers(const char* key) { return npy_to_int64(npz_.read(key, kMaxMemberBytes), where(key)); }
  std::string where(const char* key) const { return file_ + ": key '" + std::string(key) + "'"; }
  const std::string& file() const { return file_; }

 private:
  NpzReader npz_;
  std::string file_;
};

std::string gender_from_name(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  if (name.find("female") != std::string::npos) return "female";
  if (name.find("male") != std::string::npos) return "male";
  return "neutral";
}

}  // namespace

BodyModel load_smplx(const std::filesystem::path& path, const SmplxLoadOptions& options) {
  SmplxFile file(path);
  const NpyHeader v_header = file.expect("v_template", {0, 3}, "(vertices, 3)");
  const uint64_t v = v_header.shape[0];
  const std::string vs = std::to_string(v);
  if (v == 0 || v > (1u << 24)) throw Error(file.where("v_template") + " holds " + vs + " vertices");
  const NpyHeader f_header = file.expect("f", {0, 3}, "(triangles, 3)");
  // A closed mesh has about two triangles per vertex; far more is a hostile file, refused
  // before its faces are inflated.
  if (f_header.shape[0] > 4 * v) {
    throw Error(file.where("f") + " holds " + std::to_string(f_header.shape[0]) + " triangles for " + vs +
                " vertices (more than 4 per vertex)");
  }
  const NpyHeader s_header = file.expect("shapedirs", {v, 3, 0}, "(" + vs + ", 3, shapes)");
  if (s_header.shape[2] < kBodyShapes) {
    throw Error(file.where("shapedirs") + " has " + std::to_string(s_header.shape[2]) +
                " shape directions, the engine needs " + std::to_string(kBodyShapes));
  }
  file.expect("posedirs", {v, 3, kPoseFeatures}, "(" + vs + ", 3, 486)");
  file.expect("J_regressor", {kBodyJoints, v}, "(55, " + vs + "), dense");
  file.expect("weights", {v, kBodyJoints}, "(" + vs + ", 55)");
  file.expect("kintree_table", {2, kBodyJoints}, "(2, 55)");

  BodyModel body;
  body.name = path.string();
  body.gender = gender_from_name(path);
  body.vertex_count = static_cast<uint32_t>(v);
  body.shape_count = kBodyShapes;

  const std::vector<double> v_template = file.doubles("v_template");
  body.v_template.assign(v_template.begin(), v_template.end());

  for (int64_t index : file.integers("f")) {
    if (index < 0 || static_cast<uint64_t>(index) >= v) {
      throw Error(file.where("f") + " names vertex " + std::to_string(index) + " of " + vs);
    }
    body.faces.push_back(static_cast<uint32_t>(index));
  }
  (void)f_header;

  // v1.1 carries 400 directions (300 shape + 100 expression): β is the first 10.
  const uint64_t shapes_in_file = s_header.shape[2];
  const std::vector<double> shapedirs = file.doubles("shapedirs");
  body.shapedirs.resize(v * 3 * kBodyShapes);
  for (uint64_t row = 0; row < v * 3; ++row) {
    for (uint32_t k = 0; k < kBodyShapes; ++k) {
      body.shapedirs[row * kBodyShapes + k] = static_cast<float>(shapedirs[row * shapes_in_file + k]);
    }
  }

  // The two big arrays the engine uses as they are go straight to float.
  body.posedirs = file.floats("posedirs");
  body.skin_weights = file.floats("weights");

  const std::vector<double> regressor = file.doubles("J_regressor");
  body.joint_template.assign(size_t{kBodyJoints} * 3, 0.0f);
  body.joint_shapedirs.assign(size_t{kBodyJoints} * 3 * kBodyShapes, 0.0f);
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    double joint[3] = {0, 0, 0};
    std::vector<double> dirs(3 * kBodyShapes, 0.0);
    for (uint64_t i = 0; i < v; ++i) {
      const double w = regressor[j * v + i];
      if (w == 0.0) continue;
      for (int c = 0; c < 3; ++c) {
        joint[c] += w * v_template[i * 3 + c];
        for (uint32_t k = 0; k < kBodyShapes; ++k) {
          dirs[c * kBodyShapes + k] += w * shapedirs[(i * 3 + c) * shapes_in_file + k];
        }
      }
    }
    for (int c = 0; c < 3; ++c) body.joint_template[j * 3 + c] = static_cast<float>(joint[c]);
    for (uint32_t k = 0; k < 3 * kBodyShapes; ++k)
      body.joint_shapedirs[j * 3 * kBodyShapes + k] = static_cast<float>(dirs[k]);
  }

  // Row 0 of kintree_table is the parent list; the releases store the root's as 2^32 - 1.
  const std::vector<int64_t> kintree = file.integers("kintree_table");
  body.parents.assign(kBodyJoints, -1);
  for (uint32_t j = 1; j < kBodyJoints; ++j) {
    const int64_t parent = kintree[j];
    if (parent != kSmplxParents[j]) {
      throw Error(file.where("kintree_table") + ": joint " + std::to_string(j) + " (" + kSmplxJointNames[j] +
                  ") has parent " + std::to_string(parent) + ", SMPL-X's is " + std::to_string(kSmplxParents[j]));
    }
    body.parents[j] = static_cast<int32_t>(parent);
  }

  body.markers = default_smplx_markers(body);
  if (options.marker_file) body.markers = load_marker_table(*options.marker_file, body.markers, body.vertex_count);
  try {
    validate_body_model(body);
  } catch (const Error& e) {
    throw Error(file.file() + ": " + e.what());
  }
  return body;
}

}  // namespace toho
