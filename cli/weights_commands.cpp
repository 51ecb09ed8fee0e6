// `toho init-weights` and `toho info`: make a seeded random model file; describe a model file.
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/option_reader.hpp"
#include "toho/backend.hpp"
#include "toho/body.hpp"
#include "toho/default_model.hpp"
#include "toho/error.hpp"
#include "toho/generator.hpp"
#include "toho/model.hpp"
#include "weights_format/model_layout.hpp"

namespace toho::cli {

const char* const kInitWeightsHelp =
    "usage: toho init-weights --out FILE [--preset demo|paper] [--seed N] [--dtype f32|f16|bf16] [--force]\n"
    "  Writes a model with seeded random weights (PyTorch's default init), marked untrained.\n"
    "  --preset   paper: the docs/MODEL.md sizes; demo: a smaller model (default demo)\n"
    "  --seed     random seed, a non-negative integer (default 0)\n"
    "  --dtype    storage type of every tensor (default f32)\n"
    "  --force    replace FILE if it exists\n";

const char* const kInfoHelp =
    "usage: toho info [FILE | --default] [--json]\n"
    "  Validates a model file and prints its manifest, its envelope (the requests it was trained\n"
    "  on, when the manifest has one), the parameter count of each network, its size and the\n"
    "  dtypes it stores. With --default or no FILE: the embedded default model, the one toho\n"
    "  generate runs without --model.\n";

namespace {

uint64_t parse_seed(const std::string& text) {
  if (text.empty() || text.size() > 19 || text.find_first_not_of("0123456789") != std::string::npos) {
    throw UsageError("toho init-weights: --seed must be a non-negative integer, not '" + text + "'");
  }
  return std::stoull(text);
}

StorageType parse_storage(const std::string& text, const char* command) {
  if (text == "f32") return StorageType::f32;
  if (text == "f16") return StorageType::f16;
  if (text == "bf16") return StorageType::bf16;
  throw UsageError(std::string(command) + ": --dtype must be f32, f16 or bf16, not '" + text + "'");
}

const char* storage_name(StorageType storage) { return weights::dtype_name(weights::file_dtype(storage)); }

// "object_distance [0.4, 4.0] m, betas [-2.0, 2.0]", or why there is none.
std::string envelope_line(const std::optional<ModelEnvelope>& envelope) {
  if (!envelope) return "none (no envelope warnings for requests)";
  std::string line;
  for (const auto& field : kEnvelopeFields) {
    const auto& range = (*envelope).*(field.range);
    if (!range) continue;
    line += (line.empty() ? "" : ", ") + std::string(field.key) + " [" + nlohmann::json(range->min).dump() + ", " +
            nlohmann::json(range->max).dump() + "]" + (*field.unit != 0 ? " " + std::string(field.unit) : "");
  }
  return line.empty() ? "{} (no ranges)" : line;
}

}  // namespace

int init_weights_command(const std::vector<std::string>& args) {
  std::string out, preset = "demo";
  uint64_t seed = 0;
  StorageType storage = StorageType::f32;
  bool force = false;
  OptionReader r("toho init-weights", args);
  while (r.next()) {
    if (r.is("--out")) {
      out = r.value();
    } else if (r.is("--preset")) {
      preset = r.value();
      if (preset != "demo" && preset != "paper") {
        throw UsageError("toho init-weights: --preset must be demo or paper, not '" + preset + "'");
      }
    } else if (r.is("--seed")) {
      seed = parse_seed(r.value());
    } else if (r.is("--dtype")) {
      storage = parse_storage(r.value(), "toho init-weights");
    } else if (r.is("--force")) {
      force = true;
    } else {
      r.unknown();
    }
  }
  if (out.empty()) throw UsageError("toho init-weights: --out FILE is required");
  refuse_overwrite("toho init-weights", out, force);
  ModelManifest manifest = manifest_preset(preset);
  manifest.provenance = "untrained: toho init-weights --preset " + preset + " --seed " + std::to_string(seed);
  save_model(init_model(manifest, seed), out, storage);
  std::cout << "wrote " << out << " (" << preset << " preset, seed " << seed << ", " << storage_name(storage) << ")\n";
  return 0;
}

int info_command(const std::vector<std::string>& args) {
  std::string path;
  bool json_output = false, embedded = false;
  OptionReader r("toho info", args);
  while (r.next()) {
    if (r.is("--json")) {
      json_output = true;
    } else if (r.is("--default")) {
      embedded = true;
    } else if (!r.take_positional(path)) {
      throw UsageError("toho info: one FILE only (got '" + path + "' and '" + r.arg() + "')");
    }
  }
  if (embedded && !path.empty()) throw UsageError("toho info: give FILE or --default, not both");
  embedded = path.empty();
  const Model model = embedded ? load_default_model() : load_model(path);
  // What the output names: the file, or the embedded one.
  const std::string shown = embedded ? "the embedded default model (" + std::string(default_model_name()) + ")" : path;
  // The checks `toho generate` makes of a model, all of them: a Generator is built on the cpu
  // backend (the networks uploaded, every head and size checked) and dropped.
  try {
    const std::unique_ptr<Backend> cpu = make_cpu_backend();
    const Generator generator(*cpu, model, procedural_body());
  } catch (const Error& e) {
    throw Error(shown + ": toho generate cannot run this model: " + e.what());
  }
  std::map<std::string, uint64_t> dtype_counts;
  for (const auto& [name, tensor] : model.tensors) ++dtype_counts[storage_name(tensor.stored_as)];
  const auto sizes = network_sizes(model.manifest);
  uint64_t total = 0;
  for (const auto& s : sizes) total += s.parameters;
  const uint64_t bytes = embedded ? default_model_bytes().size() : std::filesystem::file_size(path);

  if (json_output) {
    nlohmann::json out;
    out["file"] = embedded ? std::string(default_model_name()) : path;
    out["embedded"] = embedded;
    out["bytes"] = bytes;
    out["manifest"] = nlohmann::json::parse(model.manifest.to_json());
    for (const auto& s : sizes) out["networks"][s.network] = {{"tensors", s.tensors}, {"parameters", s.parameters}};
    out["parameters"] = total;
    out["dtypes"] = dtype_counts;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << shown << ": " << bytes << " bytes, " << model.tensors.size() << " tensors, " << total << " parameters\n"
            << "provenance: " << model.manifest.provenance << "\n"
            << "envelope: " << envelope_line(model.manifest.envelope) << "\n"
            << "manifest:\n"
            << nlohmann::json::parse(model.manifest.to_json()).dump(2) << "\n"
            << "networks:\n";
  for (const auto& s : sizes) {
    std::cout << "  " << s.network << ": " << s.parameters << " parameters in " << s.tensors << " tensors\n";
  }
  std::cout << "dtypes:";
  for (const auto& [dtype, count] : dtype_counts) std::cout << " " << dtype << " x" << count;
  std::cout << "\n";
  return 0;
}

}  // namespace toho::cli
