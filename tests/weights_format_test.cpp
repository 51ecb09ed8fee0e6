// The toho-weights format: dtype conversion, the safetensors writer and reader, the manifest,
// the schema check, seeded init, and model-level errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "tests/expect_error.hpp"
#include "toho/default_model.hpp"
#include "toho/error.hpp"
#include "toho/model.hpp"
#include "weights_format/model_layout.hpp"
#include "weights_format/safetensors.hpp"

namespace toho {
namespace {

using weights::DType;

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("toho_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

// The python `tiny` preset (python/toho_ref/manifest.py): small, with a contact head.
ModelManifest tiny_manifest() {
  ModelManifest m = manifest_preset("paper");
  m.provenance = "untrained: test";
  m.tasks = {"lift", "pass"};
  m.goal_tasks = {"touch", "lift", "pass"};
  m.object_latent = m.goal_latent = 4;
  m.object_hidden = m.goal_hidden = 16;
  m.bps_points = 64;
  m.hyper_hidden = 16, m.inr_layers = 2, m.inr_width = 16, m.fmm_rank = 2, m.time_frequencies = 4;
  m.contact_head = true;
  return m;
}

using toho::testing::expect_error_containing;

TEST(DType, HalfPrecisionKnownValues) {
  EXPECT_EQ(weights::f16_to_f32(0x3c00), 1.0f);
  EXPECT_EQ(weights::f16_to_f32(0xc000), -2.0f);
  EXPECT_EQ(weights::f16_to_f32(0x0001), std::ldexp(1.0f, -24));  // smallest subnormal
  EXPECT_EQ(weights::f16_to_f32(0x7bff), 65504.0f);
  EXPECT_TRUE(std::isinf(weights::f16_to_f32(0x7c00)));
  EXPECT_TRUE(std::isnan(weights::f16_to_f32(0x7e00)));
  EXPECT_EQ(weights::f32_to_f16(1.0f), 0x3c00);
  EXPECT_EQ(weights::f32_to_f16(65504.0f), 0x7bff);
  EXPECT_EQ(weights::f32_to_f16(1e6f), 0x7c00);
  EXPECT_EQ(weights::f32_to_f16(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(weights::f32_to_f16(1.0f + std::ldexp(1.0f, -11)), 0x3c00);  // tie rounds to even
  EXPECT_EQ(weights::f32_to_f16(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);
}

TEST(DType, EveryHalfRoundTripsThroughFloat) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = weights::f16_to_f32(static_cast<uint16_t>(h));
    if (std::isnan(f)) continue;
    ASSERT_EQ(weights::f32_to_f16(f), h) << "half 0x" << std::hex << h;
  }
}

TEST(DType, BFloat16RoundsToNearestEven) {
  EXPECT_EQ(weights::bf16_to_f32(0x3f80), 1.0f);
  EXPECT_EQ(weights::f32_to_bf16(1.0f), 0x3f80);
  EXPECT_EQ(weights::f32_to_bf16(std::bit_cast<float>(0x3f808000u)), 0x3f80);  // tie, even stays
  EXPECT_EQ(weights::f32_to_bf16(std::bit_cast<float>(0x3f818000u)), 0x3f82);  // tie, odd rounds up
  EXPECT_TRUE(std::isnan(weights::bf16_to_f32(weights::f32_to_bf16(std::nanf("")))));
}

TEST(Safetensors, WriterOutputParsesBackWithEveryByte) {
  std::vector<weights::TensorToWrite> tensors;
  tensors.push_back({"b.half",
                     DType::f16,
                     {3},
                     {std::byte{1}, std::byte{2}, std::byte{3}, std::byte{4}, std::byte{5}, std::byte{6}}});
  tensors.push_back({"a.float", DType::f32, {2, 1}, std::vector<std::byte>(8, std::byte{7})});
  tensors.push_back({"c.brain", DType::bf16, {1}, {std::byte{9}, std::byte{10}}});
  tensors.push_back({"d.empty", DType::f32, {0, 5}, {}});
  const auto image = weights::serialize_safetensors(tensors, {{"k", "v"}});
  uint64_t header = 0;
  std::memcpy(&header, image.data(), 8);
  EXPECT_EQ(header % 8, 0u);
  const auto layout = weights::parse_safetensors(image, "memory");
  ASSERT_EQ(layout.tensors.size(), 4u);
  EXPECT_EQ(layout.metadata.at("k"), "v");
  EXPECT_EQ(layout.tensors[0].name, "a.float");  // data in name order
  for (const auto& written : tensors) {
    const auto it = std::find_if(layout.tensors.begin(), layout.tensors.end(),
                                 [&](const auto& e) { return e.name == written.name; });
    ASSERT_NE(it, layout.tensors.end());
    EXPECT_EQ(it->dtype, written.dtype);
    EXPECT_EQ(it->shape, written.shape);
    const auto* begin = image.data() + layout.data_offset + it->begin;
    EXPECT_TRUE(std::equal(written.bytes.begin(), written.bytes.end(), begin)) << written.name;
  }
}

TEST(Safetensors, WriterRejectsInconsistentTensors) {
  expect_error_containing(
      [] {
        weights::serialize_safetensors({{"a", DType::f32, {3}, std::vector<std::byte>(8)}}, {});
      },
      "tensor 'a' has 8 bytes, its shape and dtype need 12");
  expect_error_containing(
      [] {
        weights::serialize_safetensors(
            {{"a", DType::f32, {1}, std::vector<std::byte>(4)}, {"a", DType::f32, {1}, std::vector<std::byte>(4)}}, {});
      },
      "given twice");
}

TEST(Manifest, PresetsRoundTripThroughJson) {
  for (const char* preset : {"paper", "demo"}) {
    ModelManifest m = manifest_preset(preset);
    m.provenance = "untrained";
    const ModelManifest back = ModelManifest::from_json(m.to_json());
    EXPECT_EQ(back.to_json(), m.to_json());
  }
  expect_error_containing([] { manifest_preset("huge"); }, "unknown preset 'huge'");
}

TEST(Manifest, PaperSizesMatchModelSpec) {
  const ModelManifest m = manifest_preset("paper");
  EXPECT_EQ(m.inbetween_input(), 663u);
  EXPECT_EQ(m.time_embedding_size(), 17u);
  EXPECT_EQ(m.inr_output(), 333u);
  // docs/MODEL.md, "Sizes": P = sum r(out + in) + out, about 21k.
  EXPECT_EQ(m.connector_size(), 8u * (256 + 17) + 256 + 3 * (8u * (256 + 273) + 256) + 8u * (333 + 273) + 333);
  EXPECT_EQ(m.goal_net_input(), 10u + 3 + 1024 + 7 + 16);
}

TEST(Manifest, ErrorsNameTheKey) {
  nlohmann::json good = nlohmann::json::parse(tiny_manifest().to_json());
  auto with = [&](auto change) {
    nlohmann::json j = good;
    change(j);
    return [text = j.dump()] { ModelManifest::from_json(text); };
  };
  expect_error_containing(with([](auto& j) { j["inbetween"].erase("width"); }), "manifest: inbetween.width is missing");
  expect_error_containing(with([](auto& j) { j["inbetween"]["width"] = -3; }), "inbetween.width must be an integer");
  expect_error_containing(with([](auto& j) { j["inbetween"]["contact_head"] = "yes"; }),
                          "contact_head must be true or false");
  expect_error_containing(with([](auto& j) { j["goal_tasks"] = {"lift", "pass"}; }), "goal_tasks must be [\"touch\"]");
  expect_error_containing(with([](auto& j) { j["tasks"] = {"lift", "lift"}; }), "tasks has a name twice");
  expect_error_containing(with([](auto& j) { j["version"] = 2; }), "version 2 is not supported");
  expect_error_containing(with([](auto& j) { j["bps"]["radius"] = 0; }), "bps.radius must be a number");
  expect_error_containing(with([](auto& j) { j.erase("body"); }), "manifest: body is missing");
}

// The optional envelope (docs/WEIGHTS.md, "The envelope"): absent in older files, kept when given.
TEST(Manifest, EnvelopeIsOptionalAndRoundTrips) {
  const ModelManifest plain = tiny_manifest();
  EXPECT_FALSE(ModelManifest::from_json(plain.to_json()).envelope.has_value());
  EXPECT_FALSE(nlohmann::json::parse(plain.to_json()).contains("envelope"));

  nlohmann::json j = nlohmann::json::parse(plain.to_json());
  j["envelope"] = nlohmann::json::parse(R"({"object_distance": [0.4, 4.0], "object_azimuth": [-180, 180],
      "object_height": [0.0, 1.75], "object_size": [0.03, 0.45], "betas": [-2.0, 2.0]})");
  const ModelManifest m = ModelManifest::from_json(j.dump());
  ASSERT_TRUE(m.envelope.has_value());
  const ModelEnvelope& e = *m.envelope;
  ASSERT_TRUE(e.object_distance && e.object_azimuth && e.object_height && e.object_size && e.betas);
  EXPECT_EQ(e.object_distance->min, 0.4);
  EXPECT_EQ(e.object_distance->max, 4.0);
  EXPECT_EQ(e.object_azimuth->min, -180.0);
  EXPECT_EQ(e.object_height->max, 1.75);
  EXPECT_EQ(e.object_size->min, 0.03);
  EXPECT_EQ(e.betas->min, -2.0);
  EXPECT_EQ(nlohmann::json::parse(m.to_json())["envelope"], j["envelope"]);
  EXPECT_EQ(ModelManifest::from_json(m.to_json()).to_json(), m.to_json());

  // Every key is optional; a range may be a single value.
  j["envelope"] = {{"betas", {-1.5, 1.5}}, {"object_height", {0.9, 0.9}}};
  const ModelManifest partial = ModelManifest::from_json(j.dump());
  ASSERT_TRUE(partial.envelope.has_value());
  EXPECT_FALSE(partial.envelope->object_distance.has_value());
  EXPECT_EQ(partial.envelope->betas->max, 1.5);
  EXPECT_EQ(nlohmann::json::parse(partial.to_json())["envelope"], j["envelope"]);
  j["envelope"] = nlohmann::json::object();
  EXPECT_TRUE(ModelManifest::from_json(j.dump()).envelope.has_value());

  // ... and a model file carries it.
  Model model = init_model(tiny_manifest(), 4);
  model.manifest.envelope = partial.envelope;
  const std::string path = temp_path("envelope.safetensors");
  save_model(model, path);
  EXPECT_EQ(load_model(path).manifest.to_json(), partial.to_json());
  std::filesystem::remove(path);
}

TEST(Manifest, EnvelopeErrorsNameTheKey) {
  const nlohmann::json good = nlohmann::json::parse(tiny_manifest().to_json());
  auto with_envelope = [&](const std::string& envelope) {
    std::string text = good.dump();
    text.insert(text.size() - 1, ",\"envelope\":" + envelope);  // verbatim, as a writer may have spelled it
    return [text] { ModelManifest::from_json(text); };
  };
  const std::string range = "must be [min, max], two finite numbers with min <= max, found ";
  expect_error_containing(with_envelope(R"({"object_distance": [4.0, 0.4]})"),
                          "manifest: envelope.object_distance " + range + "[4.0,0.4]");
  // Non-finite bounds: JSON has no such numbers; the parser refuses an overflow and python's NaN.
  expect_error_containing(with_envelope(R"({"object_size": [0.1, 1e999]})"), "manifest: not valid JSON: ");
  expect_error_containing(with_envelope(R"({"betas": [-2, NaN]})"), "manifest: not valid JSON: ");
  expect_error_containing(with_envelope(R"({"object_height": [0.5]})"), "envelope.object_height " + range + "[0.5]");
  expect_error_containing(with_envelope(R"({"object_height": [0, 1, 2]})"), "envelope.object_height " + range);
  expect_error_containing(with_envelope(R"({"object_azimuth": "-90,90"})"), "envelope.object_azimuth " + range);
  expect_error_containing(with_envelope(R"({"object_azimuth": [-90, "90"]})"), "envelope.object_azimuth " + range);
  expect_error_containing(with_envelope(R"({"object_azimuth": {"min": -90, "max": 90}})"),
                          "envelope.object_azimuth " + range);
  expect_error_containing(with_envelope(R"({"object_reach": [0, 1]})"),
                          "manifest: envelope.object_reach is not an envelope key (object_distance, object_azimuth, "
                          "object_height, object_size, betas)");
  expect_error_containing(with_envelope("[0.4, 4.0]"), "manifest: envelope must be an object, found [0.4,4.0]");
}

TEST(Model, InitIsDeterministicAndSeedDependent) {
  const ModelManifest m = tiny_manifest();
  const Model a = init_model(m, 5), b = init_model(m, 5), c = init_model(m, 6);
  EXPECT_EQ(a.tensors.at("goal_net.rb1.fc1.weight").values, b.tensors.at("goal_net.rb1.fc1.weight").values);
  EXPECT_NE(a.tensors.at("goal_net.rb1.fc1.weight").values, c.tensors.at("goal_net.rb1.fc1.weight").values);
  const auto& w = a.tensors.at("inbetween.hyper.fc0.weight");
  const float bound = 1.0f / std::sqrt(static_cast<float>(m.inbetween_input()));
  for (float v : w.values) ASSERT_LE(std::fabs(v), bound);
  EXPECT_EQ(a.tensors.at("inbetween.hyper.res1.alpha").values, std::vector<float>{0.1f});
  for (size_t p = 0; p < m.bps_points; ++p) {
    const float* q = a.tensors.at("bps.basis").values.data() + 3 * p;
    ASSERT_LE(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]), 0.15f + 1e-6f);
  }
}

TEST(Model, SaveLoadKeepsEveryValueInEveryStorageType) {
  const Model model = init_model(tiny_manifest(), 1);
  for (auto storage : {StorageType::f32, StorageType::f16, StorageType::bf16}) {
    const std::string path = temp_path("roundtrip.safetensors");
    save_model(model, path, storage);
    const Model back = load_model(path);
    EXPECT_EQ(back.manifest.to_json(), model.manifest.to_json());
    ASSERT_EQ(back.tensors.size(), model.tensors.size());
    for (const auto& [name, tensor] : model.tensors) {
      const auto& loaded = back.tensors.at(name);
      EXPECT_EQ(loaded.shape, tensor.shape);
      for (size_t i = 0; i < tensor.values.size(); ++i) {
        const float tolerance =
            storage == StorageType::f32
                ? 0.0f
                : std::fabs(tensor.values[i]) * (storage == StorageType::f16 ? 1e-3f : 8e-3f) + 1e-7f;
        ASSERT_NEAR(loaded.values[i], tensor.values[i], tolerance) << name << "[" << i << "]";
      }
    }
    std::filesystem::remove(path);
  }
}

TEST(Model, FileRoundTripKeepsEveryByte) {
  const std::string first = temp_path("first.safetensors"), second = temp_path("second.safetensors");
  save_model(init_model(tiny_manifest(), 2), first, StorageType::f16);
  save_model(load_model(first), second, StorageType::f16);
  const weights::SafetensorsFile a(first), b(second);
  ASSERT_EQ(a.layout().tensors.size(), b.layout().tensors.size());
  for (const auto& entry : a.layout().tensors) {
    const auto* other = b.find(entry.name);
    ASSERT_NE(other, nullptr) << entry.name;
    const auto x = a.bytes(entry), y = b.bytes(*other);
    EXPECT_TRUE(x.size() == y.size() && std::equal(x.begin(), x.end(), y.begin())) << entry.name;
  }
  std::filesystem::remove(first);
  std::filesystem::remove(second);
}

// Model-level errors, from a valid tiny model with one thing broken.
std::string write_variant(const Model& model, const std::function<void(std::vector<weights::TensorToWrite>&)>& edit,
                          const std::string& manifest) {
  std::vector<weights::TensorToWrite> tensors;
  for (const auto& [name, t] : model.tensors) {
    weights::TensorToWrite w{name, DType::f32, t.shape, std::vector<std::byte>(t.values.size() * 4)};
    std::memcpy(w.bytes.data(), t.values.data(), w.bytes.size());
    tensors.push_back(std::move(w));
  }
  edit(tensors);
  const std::string path = temp_path("variant.safetensors");
  weights::write_file_atomically(path, weights::serialize_safetensors(tensors, {{"toho", manifest}}));
  return path;
}

TEST(Model, SchemaErrorsNameTheTensor) {
  const Model model = init_model(tiny_manifest(), 3);
  const std::string manifest = model.manifest.to_json();
  auto expect = [&](const std::function<void(std::vector<weights::TensorToWrite>&)>& edit,
                    const std::string& fragment) {
    const std::string path = write_variant(model, edit, manifest);
    expect_error_containing([&] { load_model(path); }, fragment);
    std::filesystem::remove(path);
  };
  auto named = [](std::vector<weights::TensorToWrite>& ts, const std::string& name) -> weights::TensorToWrite& {
    return *std::find_if(ts.begin(), ts.end(), [&](const auto& t) { return t.name == name; });
  };
  {  // the unedited variant loads: each error below comes from its one edit
    const std::string path = write_variant(
        model, [](auto&) {}, manifest);
    EXPECT_NO_THROW(load_model(path));
    std::filesystem::remove(path);
  }
  expect([&](auto& ts) { std::erase_if(ts, [](const auto& t) { return t.name == "bps.basis"; }); },
         "missing tensor 'bps.basis' (expected shape [64, 3])");
  expect(
      [](auto& ts) {
        ts.push_back({"goal_net.extra", DType::f32, {1}, std::vector<std::byte>(4)});
      },
      "unexpected tensor 'goal_net.extra'");
  expect(
      [&](auto& ts) {
        auto& t = named(ts, "inbetween.hyper.res1.alpha");
        t.shape = {1, 1};
      },
      "tensor 'inbetween.hyper.res1.alpha' has shape [1, 1], expected [1]");
  expect(
      [&](auto& ts) {
        auto& t = named(ts, "object_sampler.rb3.fc2.bias");
        const float nan = std::nanf("");
        std::memcpy(t.bytes.data() + 8, &nan, 4);
      },
      "tensor 'object_sampler.rb3.fc2.bias' element 2 is NaN");
  expect(
      [&](auto& ts) {
        auto& t = named(ts, "goal_net.norm.std");
        const float inf = INFINITY;
        std::memcpy(t.bytes.data(), &inf, 4);
      },
      "element 0 is infinite");
}

// tests/fixtures/tiny_model.safetensors is written by python/make_fixtures.py.
TEST(Model, PythonWrittenFixtureLoadsAndRoundTripsByteForByte) {
  const std::string fixture = std::string(TOHO_SOURCE_DIR) + "/tests/fixtures/tiny_model.safetensors";
  const Model model = load_model(fixture);
  ModelManifest expected = tiny_manifest();  // python's `tiny` preset; provenance is free text
  expected.provenance = model.manifest.provenance;
  EXPECT_EQ(model.manifest.to_json(), expected.to_json());
  const std::string copy = temp_path("fixture_copy.safetensors");
  save_model(model, copy, StorageType::f32);
  const weights::SafetensorsFile original(fixture), rewritten(copy);
  ASSERT_EQ(original.layout().tensors.size(), rewritten.layout().tensors.size());
  for (const auto& entry : original.layout().tensors) {
    const auto* other = rewritten.find(entry.name);
    ASSERT_NE(other, nullptr) << entry.name;
    const auto x = original.bytes(entry), y = rewritten.bytes(*other);
    EXPECT_TRUE(x.size() == y.size() && std::equal(x.begin(), x.end(), y.begin())) << entry.name;
  }
  std::filesystem::remove(copy);
}

// The default model compiled into the library (cmake/EmbedFile.cmake): byte for byte the file
// it was built from, and a valid model. Its values are not checked: the file is retrained.
TEST(DefaultModel, IsTheEmbeddedFileByteForByteAndLoads) {
  const auto bytes = default_model_bytes();
  std::ifstream in(TOHO_DEFAULT_MODEL, std::ios::binary);
  ASSERT_TRUE(in) << TOHO_DEFAULT_MODEL;
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.size(), file.size());
  EXPECT_EQ(std::memcmp(bytes.data(), file.data(), file.size()), 0);
  EXPECT_EQ(std::filesystem::path(TOHO_DEFAULT_MODEL).filename().string(), default_model_name());

  const Model embedded = load_default_model();
  const Model from_file = load_model(TOHO_DEFAULT_MODEL);
  EXPECT_EQ(embedded.manifest.to_json(), from_file.manifest.to_json());
  ASSERT_EQ(embedded.tensors.size(), expected_tensors(embedded.manifest).size());
  for (const auto& [name, tensor] : from_file.tensors) {
    const auto it = embedded.tensors.find(name);
    ASSERT_NE(it, embedded.tensors.end()) << name;
    EXPECT_EQ(it->second.values, tensor.values) << name;
  }
}

TEST(DefaultModel, InMemoryErrorsNameTheSource) {
  const auto bytes = default_model_bytes();
  try {
    load_model(bytes.first(bytes.size() - 1), "the embedded default model");
    ADD_FAILURE() << "a truncated image loaded";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("the embedded default model: tensor '", 0), 0u) << message;
    EXPECT_NE(message.find("(truncated file?)"), std::string::npos) << message;
  }
  expect_error_containing([&] { load_model(bytes.first(4), "the embedded default model"); },
                          "the embedded default model: file has 4 bytes");
}

TEST(Model, NetworkSizesCountEveryParameter) {
  const ModelManifest m = manifest_preset("paper");
  uint64_t total = 0, tensors = 0;
  for (const auto& s : network_sizes(m)) total += s.parameters, tensors += s.tensors;
  uint64_t expected = 0;
  for (const auto& spec : expected_tensors(m)) {
    uint64_t n = 1;
    for (uint64_t d : spec.shape) n *= d;
    expected += n;
  }
  EXPECT_EQ(total, expected);
  EXPECT_EQ(tensors, expected_tensors(m).size());
  EXPECT_GT(total, 11'000'000u);  // docs/MODEL.md: the connector alone holds about 11M
}

}  // namespace
}  // namespace toho
