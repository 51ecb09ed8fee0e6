// Every file of the hostile corpus (tests/hostile/, made by make_hostile.py) gives one
// toho::Error that names the file and says what is wrong.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <span>

#include "toho/error.hpp"
#include "toho/model.hpp"

namespace toho {
namespace {

const std::string kHostileDir = std::string(TOHO_SOURCE_DIR) + "/tests/hostile/";

std::vector<std::pair<std::string, std::string>> hostile_cases() {
  std::ifstream in(kHostileDir + "cases.json");
  const nlohmann::json table = nlohmann::json::parse(in);
  std::vector<std::pair<std::string, std::string>> cases;
  for (const auto& [file, message] : table.items()) cases.emplace_back(file, message.get<std::string>());
  return cases;
}

class HostileFile : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(HostileFile, GivesOneClearError) {
  const auto& [file, expected] = GetParam();
  const std::string path = kHostileDir + file;
  try {
    load_model(path);
    FAIL() << path << " loaded without an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(expected), std::string::npos) << "message: " << message;
    EXPECT_EQ(message.rfind(path, 0), 0u) << "the message should start with the file: " << message;
  }
}

// The same checks on a file image in memory (load_model(bytes, source), as the embedded
// default model is loaded): the same message, naming the source instead of the path.
TEST_P(HostileFile, GivesTheSameErrorFromMemory) {
  const auto& [file, expected] = GetParam();
  std::ifstream in(kHostileDir + file, std::ios::binary);
  const std::string contents((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string source = "the embedded default model";
  try {
    load_model(std::as_bytes(std::span(contents.data(), contents.size())), source);
    FAIL() << file << " loaded from memory without an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(expected), std::string::npos) << "message: " << message;
    EXPECT_EQ(message.rfind(source + ": ", 0), 0u) << "the message should start with the source: " << message;
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, HostileFile, ::testing::ValuesIn(hostile_cases()), [](const auto& test_info) {
  std::string name = test_info.param.first.substr(0, test_info.param.first.find('.'));
  return name;
});

TEST(HostileFile, CorpusIsNotEmpty) { EXPECT_GE(hostile_cases().size(), 20u); }

TEST(HostileFile, MissingFileNamesThePath) {
  try {
    load_model("/nonexistent/model.safetensors");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open /nonexistent/model.safetensors"), std::string::npos) << e.what();
  }
}

TEST(HostileFile, DirectoryIsNotAModel) { EXPECT_THROW(load_model(kHostileDir), Error); }

// A header of `tensors` empty F32 tensors: valid safetensors, but no TOHO manifest.
std::vector<std::byte> wide_header(size_t tensors) {
  std::string header = "{";
  for (size_t i = 0; i < tensors; ++i) {
    header += (i ? ",\"t" : "\"t") + std::to_string(i) + "\":{\"dtype\":\"F32\",\"shape\":[0],\"data_offsets\":[0,0]}";
  }
  header += "}";
  std::vector<std::byte> file(8 + header.size());
  const uint64_t length = header.size();
  std::memcpy(file.data(), &length, 8);
  std::memcpy(file.data() + 8, header.data(), header.size());
  return file;
}

// Over the tensor limit: refused by count. Before the limit, a 300,000-tensor header took
// minutes (the JSON parser was quadratic in an object's width); now both sides are linear.
TEST(HostileFile, TooManyTensorsAreRefusedByCount) {
  try {
    load_model(wide_header(65537), "wide.safetensors");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wide.safetensors: header names 65537 tensors, over the limit of 65536"),
              std::string::npos)
        << e.what();
  }
}

// At the limit the header parses (and the file is refused for its missing manifest).
TEST(HostileFile, AHeaderAtTheTensorLimitParses) {
  try {
    load_model(wide_header(65536), "wide.safetensors");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no TOHO manifest"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace toho
