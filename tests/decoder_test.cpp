// Stages 1 and 2 (the object sampler and the goal net, both the cVAE decoder D): against the
// PyTorch golden fixtures (tests/fixtures/, written by python/make_fixtures.py) on both
// backends, Vulkan against cpu on odd batches, the input builders, and the errors.
#include <random>

#include "tests/backend_fixture.hpp"
#include "tests/expect_close.hpp"
#include "tests/expect_error.hpp"
#include "toho/decoder.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::testing {
namespace {

const std::string kFixtures = std::string(TOHO_SOURCE_DIR) + "/tests/fixtures/";

std::vector<float> fixture(const std::string& file, const std::string& name) {
  const weights::SafetensorsFile f(kFixtures + file);
  const auto* entry = f.find(name);
  if (entry == nullptr) throw Error(file + " has no tensor " + name);
  std::vector<float> values(entry->elements());
  weights::decode_to_f32(entry->dtype, f.bytes(*entry), values);
  return values;
}

// Columns [first, first + count) of a rows x width matrix.
std::vector<float> columns(std::span<const float> m, size_t width, size_t first, size_t count) {
  std::vector<float> out;
  for (size_t r = 0; r < m.size() / width; ++r) {
    const auto row = m.begin() + static_cast<std::ptrdiff_t>(r * width + first);
    out.insert(out.end(), row, row + static_cast<std::ptrdiff_t>(count));
  }
  return out;
}

std::vector<float> uniform(size_t count, uint32_t seed, float lo = -1.0f, float hi = 1.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(count);
  for (auto& e : v) e = u(rng);
  return v;
}

std::vector<float> run(Backend& backend, const CvaeDecoder& decoder, std::span<const float> input) {
  const auto rows = static_cast<uint32_t>(input.size() / decoder.input_size());
  Tensor x = backend.create_tensor(input.size());
  backend.write(x, input);
  const Tensor y = decoder.forward(x, rows);
  std::vector<float> out(uint64_t{rows} * decoder.output_size());
  backend.read(y, out);
  return out;
}

// D in double, straight from docs/MODEL.md, "Building blocks" on the stored tensors (no folding, the
// concatenation built): the reference for shapes the fixtures do not cover.
std::vector<float> reference_decoder(const Model& model, const CvaeDecoder& decoder, std::span<const float> input) {
  const std::string p = decoder.prefix() + ".";
  const size_t in = decoder.input_size(), hidden = decoder.hidden_size(), rows = input.size() / in;
  using Rows = std::vector<std::vector<double>>;
  auto lrelu = [](double v) { return v >= 0.0 ? v : 0.2 * v; };
  auto linear = [&](const std::string& name, const Rows& x) {
    const auto& w = model.tensors.at(name + ".weight");
    const auto& b = model.tensors.at(name + ".bias").values;
    const size_t out = w.shape[0], fin = w.shape[1];
    Rows y(x.size(), std::vector<double>(out));
    for (size_t r = 0; r < x.size(); ++r) {
      for (size_t i = 0; i < out; ++i) {
        double sum = b[i];
        for (size_t j = 0; j < fin; ++j) sum += double{w.values[i * fin + j]} * x[r][j];
        y[r][i] = sum;
      }
    }
    return y;
  };
  auto apply = [&](Rows x, auto f) {
    for (auto& row : x) {
      for (auto& v : row) v = f(v);
    }
    return x;
  };
  auto res_block = [&](const std::string& name, const Rows& x) {
    const Rows h = linear(name + ".fc2", apply(linear(name + ".fc1", x), lrelu));
    const Rows s = model.tensors.count(name + ".fc3.weight") ? apply(linear(name + ".fc3", x), lrelu) : x;
    Rows y = h;
    for (size_t r = 0; r < y.size(); ++r) {
      for (size_t i = 0; i < y[r].size(); ++i) y[r][i] = lrelu(h[r][i] + s[r][i]);
    }
    return y;
  };
  const auto& mean = model.tensors.at(p + "norm.mean").values;
  const auto& std_dev = model.tensors.at(p + "norm.std").values;
  Rows x0(rows, std::vector<double>(in));
  for (size_t r = 0; r < rows; ++r) {
    for (size_t j = 0; j < in; ++j) x0[r][j] = (double{input[r * in + j]} - mean[j]) / std_dev[j];
  }
  Rows x = res_block(p + "rb1", x0);
  Rows cat = x0;
  for (size_t r = 0; r < rows; ++r) cat[r].insert(cat[r].end(), x[r].begin(), x[r].end());
  x = res_block(p + "rb3", res_block(p + "rb2", cat));
  EXPECT_EQ(x[0].size(), hidden);
  std::vector<float> out(rows * decoder.output_size());
  for (const auto& head : decoder.heads()) {
    const Rows y = linear(p + "head_" + head.name, x);
    for (size_t r = 0; r < rows; ++r) {
      for (size_t i = 0; i < head.size; ++i)
        out[r * decoder.output_size() + head.offset + i] = static_cast<float>(y[r][i]);
    }
  }
  return out;
}

class DecoderTest : public BackendTest {
 protected:
  void SetUp() override {
    BackendTest::SetUp();
    model_ = load_model(kFixtures + "tiny_model.safetensors");
  }
  // Every head of `prefix` on the fixture's inputs against the fixture's head outputs.
  void expect_fixture_heads(const std::string& prefix, const std::string& file) {
    const CvaeDecoder decoder(*backend_, model_, prefix);
    const auto out = run(*backend_, decoder, fixture(file, "input"));
    for (const auto& head : decoder.heads()) {
      expect_close(columns(out, decoder.output_size(), head.offset, head.size), fixture(file, head.name), 1e-5f, 1e-4f,
                   prefix + " head " + head.name);
    }
  }
  Model model_;
};

TEST_P(DecoderTest, ObjectSamplerMatchesPyTorch) {
  const CvaeDecoder decoder(*backend_, model_, "object_sampler");
  EXPECT_EQ(decoder.input_size(), 25u);  // tiny: z 4, 2 tasks, betas 10, t 3, r 6
  EXPECT_EQ(decoder.output_size(), 9u);
  ASSERT_EQ(decoder.heads().size(), 2u);
  EXPECT_EQ(decoder.heads()[1].name, "r_off");
  EXPECT_EQ(decoder.heads()[1].offset, 3u);
  expect_fixture_heads("object_sampler", "tiny_object_sampler.safetensors");
}

TEST_P(DecoderTest, GoalNetMatchesPyTorch) {
  const CvaeDecoder decoder(*backend_, model_, "goal_net");
  EXPECT_EQ(decoder.input_size(), 84u);  // tiny: betas 10, t 3, bps 64, 3 goal tasks, z 4
  EXPECT_EQ(decoder.output_size(), 330u + 3 + 297 + 3);
  EXPECT_EQ(decoder.head("rh2obj").offset, 333u);
  expect_fixture_heads("goal_net", "tiny_goal_net.safetensors");
}

TEST_P(DecoderTest, InputAsWideAsHiddenHasNoFc3AndMatchesADoubleReference) {
  // input_size == hidden: rb1's shortcut is x0 itself (no fc3), which the decoder builds from
  // the Norm alone. Random norm statistics, so that a missing Norm shows.
  ModelManifest m = model_.manifest;
  m.object_latent = 7;  // input 28 = hidden: a multiple of 4, the kernel variants the other tests use
  m.object_hidden = m.object_sampler_input();
  Model model = init_model(m, 21);
  ASSERT_EQ(model.tensors.count("object_sampler.rb1.fc3.weight"), 0u);
  model.tensors.at("object_sampler.norm.mean").values = uniform(m.object_hidden, 22, -0.5f, 0.5f);
  model.tensors.at("object_sampler.norm.std").values = uniform(m.object_hidden, 23, 0.5f, 2.0f);
  const CvaeDecoder decoder(*backend_, model, "object_sampler");
  const auto input = uniform(5 * decoder.input_size(), 24);
  expect_close(run(*backend_, decoder, input), reference_decoder(model, decoder, input), 1e-5f, 1e-4f,
               "rb1 without fc3");
  // The fixture model's networks against the same reference, on fresh inputs.
  for (const char* prefix : {"object_sampler", "goal_net"}) {
    const CvaeDecoder fixture_decoder(*backend_, model_, prefix);
    const auto x = uniform(4 * fixture_decoder.input_size(), 25);
    expect_close(run(*backend_, fixture_decoder, x), reference_decoder(model_, fixture_decoder, x), 1e-5f, 1e-4f,
                 prefix);
  }
}

TEST_P(DecoderTest, BadModelsAndInputsAreNamed) {
  const auto expect_error = expect_error_containing;
  Model wrong = model_;
  auto& fc1 = wrong.tensors.at("goal_net.rb2.fc1.weight");
  fc1.shape = {16, 99};  // rb2 reads concat[x0 (84), x (16)]: 100 columns
  fc1.values.resize(16 * 99);
  expect_error(
      [&] { CvaeDecoder(*backend_, wrong, "goal_net"); },
      "cvae decoder 'goal_net': tensor 'goal_net.rb2.fc1.weight' has shape [16, 99], the manifest implies [16, 100]");
  Model short_values = model_;
  short_values.tensors.at("object_sampler.head_r_off.bias").values.pop_back();
  expect_error([&] { CvaeDecoder(*backend_, short_values, "object_sampler"); },
               "tensor 'object_sampler.head_r_off.bias' holds 5 values, its shape [6] needs 6");
  Model missing = model_;
  missing.tensors.erase("object_sampler.rb1.fc3.bias");
  expect_error([&] { CvaeDecoder(*backend_, missing, "object_sampler"); },
               "cvae decoder 'object_sampler': the model has no tensor 'object_sampler.rb1.fc3.bias'");
  Model zero_std = model_;
  zero_std.tensors.at("goal_net.norm.std").values[7] = 0.0f;
  expect_error([&] { CvaeDecoder(*backend_, zero_std, "goal_net"); }, "tensor 'goal_net.norm.std' [7] is 0.000000");
  expect_error([&] { CvaeDecoder(*backend_, model_, "inbetween"); }, "unknown network 'inbetween'");

  const CvaeDecoder decoder(*backend_, model_, "object_sampler");
  expect_error([&] { decoder.head("pose"); }, "'object_sampler': no head named 'pose'");
  const Tensor x = backend_->create_tensor(2 * 25);
  expect_error([&] { decoder.forward(x, 0); }, "rows must be > 0");
  expect_error([&] { decoder.forward(x, 3); }, "x has 50 elements; 3 rows x 25 inputs need 75");
  expect_error([&] { decoder.forward(Tensor(), 1); }, "x has 0 elements");
}

TOHO_BOTH_BACKENDS(DecoderTest);

using DecoderVulkanTest = VulkanTest;

TEST_F(DecoderVulkanTest, OddBatchesMatchCpu) {
  // lavapipe picks the register-tile kernel; GPUs get the shared-memory one, checked here too.
  const Model model = load_model(kFixtures + "tiny_model.safetensors");
  auto cpu = make_cpu_backend();
  for (const LinearVariant variant : {LinearVariant::automatic, LinearVariant::shared_tile}) {
    auto vulkan = make_vulkan_backend(context(), {.linear_variant = variant});
    for (const char* prefix : {"object_sampler", "goal_net"}) {
      const CvaeDecoder on_vulkan(*vulkan, model, prefix), on_cpu(*cpu, model, prefix);
      for (const uint32_t rows : {1u, 7u}) {
        const auto input = uniform(uint64_t{rows} * on_cpu.input_size(), rows);
        expect_close(run(*vulkan, on_vulkan, input), run(*cpu, on_cpu, input), 1e-5f, 1e-4f,
                     std::string(prefix) + " rows " + std::to_string(rows) + " " + to_string(variant));
      }
    }
  }
}

TEST_F(DecoderVulkanTest, ForwardIsRecordedAndReadOnceWithStaging) {
  // The discrete-GPU path (device-local tensors, staging copies): a forward pass is recorded
  // work only; the read is the one submit, and the result is the one on direct memory.
  ContextOptions options = validated_options();
  options.memory = MemoryPolicy::staging;
  auto staging_context = Context::create(options);
  const Model model = load_model(kFixtures + "tiny_model.safetensors");
  auto staged = make_vulkan_backend(*staging_context);
  const CvaeDecoder decoder(*staged, model, "goal_net");
  const auto input = fixture("tiny_goal_net.safetensors", "input");
  Tensor x = staged->create_tensor(input.size());
  staged->write(x, input);
  staged->finish();
  const uint64_t before = staging_context->submit_count();
  const Tensor y = decoder.forward(x, 3);
  const Tensor y_again = decoder.forward(x, 3);
  EXPECT_EQ(staging_context->submit_count(), before);
  std::vector<float> out(3 * decoder.output_size()), again(out.size());
  staged->read(y, out);
  EXPECT_EQ(staging_context->submit_count(), before + 1);
  staged->read(y_again, again);
  EXPECT_EQ(out, again);
  auto direct = make_vulkan_backend(context());
  const CvaeDecoder on_direct(*direct, model, "goal_net");
  expect_close(out, run(*direct, on_direct, input), 1e-6f, 1e-6f, "staging vs direct");
}

TEST(DecoderInputs, ObjectSamplerInputRebuildsTheFixture) {
  const std::string file = "tiny_object_sampler.safetensors";
  const ModelManifest m = load_model(kFixtures + "tiny_model.safetensors").manifest;
  const auto input = fixture(file, "input");
  const uint32_t width = m.object_sampler_input(), rows = 3;
  ASSERT_EQ(input.size(), rows * width);
  // make_fixtures.py: the task of row b is tasks[b % |tasks|]; t_o_init and r_o_init are stored apart.
  std::vector<float> onehot;
  for (uint32_t b = 0; b < rows; ++b) {
    const auto row = one_hot(m.tasks, m.tasks[b % m.tasks.size()]);
    onehot.insert(onehot.end(), row.begin(), row.end());
  }
  const auto z = columns(input, width, 0, m.object_latent);
  const auto betas = columns(input, width, m.object_latent + m.tasks.size(), m.betas);
  const auto t_o_init = fixture(file, "t_o_init"), r_o_init = fixture(file, "r_o_init");
  const auto built = object_sampler_input(
      m, rows, {.z = z, .task_onehot = onehot, .betas = betas, .t_o_init = t_o_init, .r_o_init = r_o_init});
  EXPECT_EQ(built, input);
}

TEST(DecoderInputs, GoalNetInputRebuildsTheFixture) {
  const ModelManifest m = load_model(kFixtures + "tiny_model.safetensors").manifest;
  const auto input = fixture("tiny_goal_net.safetensors", "input");
  const uint32_t width = m.goal_net_input(), rows = 3;
  ASSERT_EQ(input.size(), rows * width);
  // The fixture stores only the whole input: the one-hot (goal task of row b: goal_tasks[b % 3])
  // is the part checked independently; the others are cut where docs/MODEL.md places them.
  std::vector<float> onehot;
  for (uint32_t b = 0; b < rows; ++b) {
    const auto row = one_hot(m.goal_tasks, m.goal_tasks[b % m.goal_tasks.size()]);
    onehot.insert(onehot.end(), row.begin(), row.end());
  }
  const size_t bps_at = m.betas + 3, z_at = bps_at + m.bps_points + m.goal_tasks.size();
  const auto betas = columns(input, width, 0, m.betas), t_o = columns(input, width, m.betas, 3);
  const auto bps = columns(input, width, bps_at, m.bps_points), z = columns(input, width, z_at, m.goal_latent);
  const auto built = goal_net_input(m, rows, {.betas = betas, .t_o = t_o, .bps = bps, .goal_onehot = onehot, .z = z});
  EXPECT_EQ(built, input);
}

TEST(DecoderInputs, OrderIsModulesPyConcatenation) {
  // python/toho_ref/modules.py: torch.cat([z, task_onehot, betas, t_o_init, r_o_init]) and
  // torch.cat([betas, t_o, bps, goal_onehot, z]), per row. Each part's values name it.
  ModelManifest m = manifest_preset("demo");
  m.tasks = {"a", "b"}, m.goal_tasks = {"touch", "a", "b"};
  m.object_latent = 2, m.goal_latent = 1, m.betas = 2, m.bps_points = 3;
  auto part = [](float base, size_t count) {
    std::vector<float> v(count);
    for (size_t i = 0; i < count; ++i) v[i] = base + static_cast<float>(i);
    return v;
  };
  const auto z = part(100, 4), betas = part(200, 4), t = part(300, 6), r = part(400, 12), bps = part(500, 6);
  const std::vector<float> task = {0, 1, 1, 0}, goal = {1, 0, 0, 0, 0, 1}, goal_z = part(600, 2);
  const std::vector<float> object_want = {100, 101, 0, 1, 200, 201, 300, 301, 302, 400, 401, 402, 403, 404, 405,
                                          102, 103, 1, 0, 202, 203, 303, 304, 305, 406, 407, 408, 409, 410, 411};
  EXPECT_EQ(object_sampler_input(m, 2, {.z = z, .task_onehot = task, .betas = betas, .t_o_init = t, .r_o_init = r}),
            object_want);
  const std::vector<float> goal_want = {200, 201, 300, 301, 302, 500, 501, 502, 1, 0, 0, 600,
                                        202, 203, 303, 304, 305, 503, 504, 505, 0, 0, 1, 601};
  EXPECT_EQ(goal_net_input(m, 2, {.betas = betas, .t_o = t, .bps = bps, .goal_onehot = goal, .z = goal_z}), goal_want);
  EXPECT_EQ(one_hot(m.goal_tasks, "b"), (std::vector<float>{0, 0, 1}));
}

TEST(DecoderInputs, ErrorsNameThePart) {
  const ModelManifest m = load_model(kFixtures + "tiny_model.safetensors").manifest;
  const auto expect_error = expect_error_containing;
  const std::vector<float> z(8), onehot(4), betas(20), t(6), r(12), too_short(5);
  expect_error(
      [&] {
        object_sampler_input(m, 2,
                             {.z = z, .task_onehot = onehot, .betas = betas, .t_o_init = t, .r_o_init = too_short});
      },
      "object_sampler_input: r_o_init has 5 values; 2 rows x 6 need 12");
  std::vector<float> bad_betas = betas;
  bad_betas[13] = std::nanf("");
  expect_error(
      [&] {
        object_sampler_input(m, 2, {.z = z, .task_onehot = onehot, .betas = bad_betas, .t_o_init = t, .r_o_init = r});
      },
      "object_sampler_input: betas row 1 column 3 is not finite");
  const std::vector<float> bps(128), goal(6);
  expect_error([&] { goal_net_input(m, 2, {.betas = betas, .t_o = t, .bps = bps, .goal_onehot = onehot, .z = z}); },
               "goal_net_input: goal_onehot has 4 values; 2 rows x 3 need 6");
  EXPECT_EQ(goal_net_input(m, 2, {.betas = betas, .t_o = t, .bps = bps, .goal_onehot = goal, .z = z}).size(),
            2u * m.goal_net_input());
  expect_error([&] { one_hot(m.tasks, "throw"); }, "one_hot: unknown task 'throw'; the model knows lift, pass");
}

}  // namespace
}  // namespace toho::testing
