// .npy and .npz: the header parser, round trips of every dtype through NpzWriter (stored and
// deflate), files numpy wrote (tests/hostile/npz/ok_*), numpy reading what NpzWriter wrote, and
// the hostile corpus (tests/hostile/npz/make_hostile_npz.py), each file with the error it gives.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "tests/expect_error.hpp"
#include "toho/error.hpp"
#include "toho/npy.hpp"
#include "toho/npz.hpp"

namespace toho {
namespace {

using testing::expect_error_containing;

const std::filesystem::path kCorpus = std::filesystem::path(TOHO_SOURCE_DIR) / "tests/hostile/npz";

std::span<const std::byte> bytes_of(std::string_view text) {
  return std::as_bytes(std::span(text.data(), text.size()));
}

// A .npy image whose header dict is `dict` verbatim (numpy's padding added), then `data`.
std::vector<std::byte> image(std::string dict, size_t data_bytes = 0, int major = 1) {
  const size_t prefix = major == 1 ? 10 : 12;
  dict.append((64 - (prefix + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::vector<std::byte> out(prefix + dict.size() + data_bytes);
  std::memcpy(out.data(), "\x93NUMPY", 6);
  out[6] = std::byte(major);
  const auto length = static_cast<uint32_t>(dict.size());
  std::memcpy(out.data() + 8, &length, major == 1 ? 2 : 4);
  std::memcpy(out.data() + prefix, dict.data(), dict.size());
  return out;
}

NpyHeader header_of(const std::string& dict) {
  const auto bytes = image(dict);
  size_t offset = 0;
  NpyHeader header = parse_npy_header(bytes, &offset, "test");
  EXPECT_EQ(offset % 64, 0u);
  return header;
}

// An array as given, consistent or not.
template <class T>
NpyArray raw_array(NpyType type, std::vector<uint64_t> shape, const std::vector<T>& values, bool fortran = false,
                   uint32_t item_size = sizeof(T)) {
  NpyArray a;
  a.header.type = type;
  a.header.item_size = item_size;
  a.header.shape = std::move(shape);
  a.header.fortran_order = fortran;
  const auto bytes = std::as_bytes(std::span(values));
  a.data.assign(bytes.begin(), bytes.end());
  return a;
}

// A valid array, as parse_npy would return it (descr filled in): through serialize_npy and back.
template <class T>
NpyArray array_of(NpyType type, std::vector<uint64_t> shape, const std::vector<T>& values, bool fortran = false,
                  uint32_t item_size = sizeof(T)) {
  const NpyArray a = raw_array(type, std::move(shape), values, fortran, item_size);
  return parse_npy(serialize_npy(a.header, a.data), "array_of");
}

// A fresh directory per test, removed afterwards.
class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = std::filesystem::temp_directory_path() / ("toho_npz_test_" + std::to_string(::getpid()) + "_" + name);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_))
      names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  std::filesystem::path dir_;
};

// ---------------------------------------------------------------------------------------------
// The header parser

TEST(NpyHeader, ReadsNumpysOwnForm) {
  const NpyHeader h = header_of("{'descr': '<f8', 'fortran_order': False, 'shape': (10475, 3), }");
  EXPECT_EQ(h.type, NpyType::float64);
  EXPECT_EQ(h.item_size, 8u);
  EXPECT_FALSE(h.fortran_order);
  EXPECT_EQ(h.shape, (std::vector<uint64_t>{10475, 3}));
  EXPECT_EQ(h.descr, "<f8");
  EXPECT_EQ(h.count(), 31425u);
  EXPECT_EQ(h.data_bytes(), 251400u);
}

TEST(NpyHeader, AcceptsAnyKeyOrderQuotesSpacingAndTrailingComma) {
  const NpyHeader h = header_of("{ \"shape\" : ( 2 ,3 ) ,\"fortran_order\":True,'descr':\"|u1\"}");
  EXPECT_EQ(h.type, NpyType::uint8);
  EXPECT_TRUE(h.fortran_order);
  EXPECT_EQ(h.shape, (std::vector<uint64_t>{2, 3}));
  EXPECT_EQ(header_of("{'descr': '<i4', 'fortran_order': False, 'shape': (), }").shape.size(), 0u);
  EXPECT_EQ(header_of("{'descr': '<i4', 'fortran_order': False, 'shape': (7,), }").count(), 7u);
  EXPECT_EQ(header_of("{'descr': '<i4', 'fortran_order': False, 'shape': (0, 3), }").count(), 0u);
  // Python 2 wrote long literals; numpy still reads them.
  EXPECT_EQ(header_of("{'descr': '<i4', 'fortran_order': False, 'shape': (3L, 2L), }").count(), 6u);
}

TEST(NpyHeader, EveryDescr) {
  const std::pair<const char*, std::pair<NpyType, uint32_t>> table[] = {
      {"<f2", {NpyType::float16, 2}},  {"<f4", {NpyType::float32, 4}}, {"=f8", {NpyType::float64, 8}},
      {"|i1", {NpyType::int8, 1}},     {"<i2", {NpyType::int16, 2}},   {"<i4", {NpyType::int32, 4}},
      {"<i8", {NpyType::int64, 8}},    {"|u1", {NpyType::uint8, 1}},   {"<u2", {NpyType::uint16, 2}},
      {"<u4", {NpyType::uint32, 4}},   {"<u8", {NpyType::uint64, 8}},  {"|b1", {NpyType::boolean, 1}},
      {"<U5", {NpyType::unicode, 20}}, {"|S3", {NpyType::bytes, 3}},   {"|O", {NpyType::object, 8}},
      {">u1", {NpyType::uint8, 1}},  // byte order means nothing for one byte
  };
  for (const auto& [descr, expected] : table) {
    const NpyHeader h = header_of(std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': (2,), }");
    EXPECT_EQ(h.type, expected.first) << descr;
    EXPECT_EQ(h.item_size, expected.second) << descr;
  }
}

TEST(NpyHeader, RejectsWhatNumpyDoesNotWrite) {
  const std::pair<const char*, const char*> cases[] = {
      {"{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }", "big-endian dtype '>i4' is not supported"},
      {"{'descr': '<c16', 'fortran_order': False, 'shape': (2,), }", "unsupported dtype '<c16'"},
      {"{'descr': 'f8', 'fortran_order': False, 'shape': (2,), }", "unsupported dtype 'f8'"},
      {"{'descr': '<M8[s]', 'fortran_order': False, 'shape': (2,), }", "unsupported dtype '<M8[s]'"},
      {"{'descr': '<f8', 'fortran_order': false, 'shape': (2,), }", "must be True or False, not 'false'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2, -3), }", "shape entry -3 is negative"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2.5,), }", "expected ',' or ')' in 'shape'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (x,), }", "shape entry 'x' is not a non-negative integer"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': 3, }", "'shape' is not a tuple"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (3,), } x", "unexpected 'x' after the header dict"},
      {"{'descr': 'a\\'b', 'fortran_order': False, 'shape': (3,), }", "escape sequences"},
      {"{'descr': '<f8' 'fortran_order': False, 'shape': (3,), }", "expected ',' or '}' after the value of 'descr'"},
      {"{descr: '<f8', 'fortran_order': False, 'shape': (3,), }", "header dict key is not a string"},
      {"{'descr': 8, 'fortran_order': False, 'shape': (3,), }", "'descr' is not a string"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (18446744073709551616,), }", "is too large"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296), }", "more than 2^64 bytes"},
      {"", "header is empty"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (3,", "unterminated header"},
  };
  for (const auto& [dict, message] : cases) {
    expect_error_containing([&] { header_of(dict); }, message);
    expect_error_containing([&] { header_of(dict); }, "test: ");
  }
}

TEST(NpyHeader, ChecksTheContainer) {
  expect_error_containing([] { parse_npy(bytes_of("\x93NUMP"), "x.npy"); },
                          "x.npy: has 5 bytes, too short for a .npy header");
  expect_error_containing([] { parse_npy(bytes_of(""), "x.npy"); }, "x.npy: is empty (0 bytes), not a .npy file");
  expect_error_containing([] { parse_npy(bytes_of("PK\x03\x04 zip"), "x.npy"); }, "it starts with \"PK\\x03\\x04 z\"");
  expect_error_containing([] { parse_npy(bytes_of("\x93NUMPY\x01\x00\x05"), "x.npy"); }, "too short for a .npy header");
  expect_error_containing([] { parse_npy(bytes_of(std::string("\x93NUMPY\x02\x00\x05\x00", 10)), "x.npy"); },
                          "too short for a .npy 2.0 header");
  expect_error_containing([] { parse_npy(bytes_of(std::string("\x93NUMPY\x01\x01\x05\x00", 10)), "x.npy"); },
                          "unsupported .npy format version 1.1");
  expect_error_containing([] { parse_npy(bytes_of(std::string("\x93NUMPY\x01\x00\xff\x00{}", 12)), "x.npy"); },
                          "header length 255 runs past the end of the data (12 bytes)");
}

TEST(NpyHeader, VersionsTwoAndThree) {
  for (int major : {2, 3}) {
    const auto bytes = image("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", 8, major);
    const NpyArray a = parse_npy(bytes, "v");
    EXPECT_EQ(a.header.count(), 2u);
    EXPECT_EQ(a.data.size(), 8u);
  }
}

TEST(NpyHeader, DataMustMatchTheShapeExactly) {
  const std::string dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (10475, 3), }";
  expect_error_containing([&] { parse_npy(image(dict, 1000), "SMPLX_NEUTRAL.npz: member 'v_template.npy'"); },
                          "SMPLX_NEUTRAL.npz: member 'v_template.npy': header says shape (10475, 3) of <f8 = "
                          "251400 bytes but 1000 bytes follow");
  expect_error_containing([&] { parse_npy(image(dict, 251401), "x"); }, "= 251400 bytes but 251401 bytes follow");
  EXPECT_EQ(parse_npy(image(dict, 251400), "x").data.size(), 251400u);
}

TEST(NpyHeader, SerializeIsWhatNumpyWrites) {
  NpyHeader h;
  h.type = NpyType::int16;
  h.item_size = 2;
  h.shape = {3};
  const std::vector<int16_t> values = {1, -2, 3};
  const auto bytes = serialize_npy(h, std::as_bytes(std::span(values)));
  const std::string expected_dict = "{'descr': '<i2', 'fortran_order': False, 'shape': (3,), }";
  ASSERT_EQ(bytes.size(), 128u + 6);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(bytes.data()) + 10, expected_dict.size()), expected_dict);
  EXPECT_EQ(static_cast<char>(bytes[127]), '\n');
  // Byte for byte what numpy wrote for the same array (tests/hostile/npz/ok_plain.npy is f4 (2, 3)).
  const NpyArray plain = read_npy(kCorpus / "ok_plain.npy");
  std::ifstream in(kCorpus / "ok_plain.npy", std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto again = serialize_npy(plain.header, plain.data);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(again.data()), again.size()), file);
  expect_error_containing([&] { serialize_npy(h, {}); }, "0 bytes of data for shape (3,) of <i2 (needs 6)");
  h.type = NpyType::object;
  expect_error_containing([&] { serialize_npy(h, {}); }, "object arrays (pickles) cannot be written");
}

// ---------------------------------------------------------------------------------------------
// Conversions

TEST(NpyConvert, FortranOrderComesBackRowMajor) {
  // 2 x 3 x 4, element (i, j, k) = 100 i + 10 j + k, stored column-major.
  std::vector<int32_t> fortran(24);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) fortran[i + 2 * j + 6 * k] = 100 * i + 10 * j + k;
  const NpyArray a = array_of(NpyType::int32, {2, 3, 4}, fortran, true);
  const auto values = npy_to_int64(a, "f");
  const auto floats = npy_to_float(a, "f");
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(values[12 * i + 4 * j + k], 100 * i + 10 * j + k);
        EXPECT_EQ(floats[12 * i + 4 * j + k], static_cast<float>(100 * i + 10 * j + k));
      }
  // Degenerate dims and empty arrays.
  EXPECT_EQ(npy_to_double(array_of(NpyType::float64, {3, 1}, std::vector<double>{1, 2, 3}, true), "f"),
            (std::vector<double>{1, 2, 3}));
  EXPECT_TRUE(npy_to_double(array_of(NpyType::float64, {0, 3}, std::vector<double>{}, true), "f").empty());
}

TEST(NpyConvert, IntegersAndTheirLimits) {
  const NpyArray big = array_of(NpyType::uint64, {2}, std::vector<uint64_t>{5, 1ull << 63});
  expect_error_containing([&] { npy_to_int64(big, "kintree"); },
                          "kintree: element 1 is 9223372036854775808, over the int64 range");
  EXPECT_EQ(npy_to_double(big, "k")[1], 9223372036854775808.0);
  const NpyArray u32 = array_of(NpyType::uint32, {1}, std::vector<uint32_t>{4294967295u});
  EXPECT_EQ(npy_to_int64(u32, "k")[0], 4294967295);
  const NpyArray floats = array_of(NpyType::float32, {1}, std::vector<float>{1.5f});
  expect_error_containing([&] { npy_to_int64(floats, "f"); },
                          "f: has dtype '<f4' (float32); an integer or bool array is needed");
  const NpyArray flags = array_of(NpyType::boolean, {3}, std::vector<uint8_t>{1, 0, 1});
  EXPECT_EQ(npy_to_int64(flags, "b"), (std::vector<int64_t>{1, 0, 1}));
  EXPECT_EQ(npy_to_float(flags, "b"), (std::vector<float>{1, 0, 1}));
  const NpyArray half = array_of(NpyType::float16, {2}, std::vector<uint16_t>{0x3c00, 0xc000});  // 1, -2
  EXPECT_EQ(npy_to_double(half, "h"), (std::vector<double>{1, -2}));
}

TEST(NpyConvert, DataThatDisagreesWithTheHeaderIsAnError) {
  NpyArray a = raw_array(NpyType::float64, {3}, std::vector<double>{1, 2});
  a.header.descr = "<f8";
  expect_error_containing([&] { npy_to_double(a, "a"); }, "a: array holds 16 bytes but shape (3,) of <f8 needs 24");
}

TEST(NpyConvert, Strings) {
  const std::u32string text = U"h\u00e9\u2713\U0001F600";
  std::vector<uint32_t> cps(text.begin(), text.end());
  cps.push_back(0);  // NUL padding
  NpyArray u = array_of(NpyType::unicode, {}, cps, false, 20);
  EXPECT_EQ(npy_to_string(u, "u"), "h\xc3\xa9\xe2\x9c\x93\xf0\x9f\x98\x80");
  u.header.shape = {1};
  EXPECT_EQ(npy_to_string(u, "u"), "h\xc3\xa9\xe2\x9c\x93\xf0\x9f\x98\x80");
  expect_error_containing([&] { npy_to_double(u, "u"); }, "u: is a string array (dtype '<U5'), not numeric");
  NpyArray s = array_of(NpyType::bytes, {}, std::vector<uint8_t>{'a', 'b', 0}, false, 3);
  EXPECT_EQ(npy_to_string(s, "s"), "ab");
  s.header.item_size = 1;
  s.header.shape = {3};
  expect_error_containing([&] { npy_to_string(s, "s"); }, "s: holds 3 strings (shape (3,)), not one");
  const NpyArray f = array_of(NpyType::float32, {}, std::vector<float>{1});
  expect_error_containing([&] { npy_to_string(f, "f"); }, "not a string");
}

TEST(NpyConvert, Names) {
  EXPECT_EQ(to_string(NpyType::float16), "float16");
  EXPECT_EQ(to_string(NpyType::boolean), "bool");
  EXPECT_EQ(to_string(NpyType::object), "object");
  EXPECT_EQ(npy_shape_string(std::vector<uint64_t>{}), "()");
  EXPECT_EQ(npy_shape_string(std::vector<uint64_t>{3}), "(3,)");
  EXPECT_EQ(npy_shape_string(std::vector<uint64_t>{10475, 3, 20}), "(10475, 3, 20)");
}

// ---------------------------------------------------------------------------------------------
// NpzWriter -> NpzReader

class NpzRoundTrip : public TempDir, public ::testing::WithParamInterface<NpzCompression> {};

TEST_P(NpzRoundTrip, EveryDtype) {
  const auto path = dir_ / "all.npz";
  const std::vector<float> f32 = {0.5f, -1.25f, 3.0e-8f, 1.0e30f, -0.0f, 7.0f};
  const std::vector<double> f64 = {1.0 / 3.0, -2.0e300, 4.9e-324};
  const std::vector<int64_t> i64 = {std::numeric_limits<int64_t>::min(), -1, 0, std::numeric_limits<int64_t>::max()};
  const std::vector<uint32_t> u32 = {0, 1, 4294967295u, 20907};
  const std::vector<int32_t> i32 = {-2147483647 - 1, 2147483647};
  const std::vector<double> scalar = {2.5};
  {
    NpzWriter writer(path, GetParam());
    writer.add("f32", std::vector<uint64_t>{2, 3}, f32);
    writer.add("f64", std::vector<uint64_t>{3}, f64);
    writer.add("i64", std::vector<uint64_t>{2, 2}, i64);
    writer.add("u32", std::vector<uint64_t>{4, 1}, u32);
    writer.add("i32", std::vector<uint64_t>{2}, i32);
    writer.add("scalar", std::vector<uint64_t>{}, scalar);
    writer.add("empty", std::vector<uint64_t>{0, 3}, std::span<const float>());
    writer.add_string("gender", "neutral");
    writer.add_string("blank", "");
    writer.add_string("unicode", "h\xc3\xa9llo \xe2\x9c\x93");
    writer.add("i8", array_of(NpyType::int8, {3}, std::vector<int8_t>{-128, 0, 127}));
    writer.add("u8", array_of(NpyType::uint8, {2}, std::vector<uint8_t>{0, 255}));
    writer.add("i16", array_of(NpyType::int16, {2}, std::vector<int16_t>{-32768, 32767}));
    writer.add("u16", array_of(NpyType::uint16, {2}, std::vector<uint16_t>{0, 65535}));
    writer.add("u64", array_of(NpyType::uint64, {2}, std::vector<uint64_t>{0, 1ull << 62}));
    writer.add("f16", array_of(NpyType::float16, {2}, std::vector<uint16_t>{0x3c00, 0xc000}));
    writer.add("b1", array_of(NpyType::boolean, {3}, std::vector<uint8_t>{1, 0, 1}));
    writer.add("bytes", array_of(NpyType::bytes, {}, std::vector<uint8_t>{'x', 'y'}, false, 2));
    writer.add("fortran", array_of(NpyType::float64, {2, 3}, std::vector<double>{0, 3, 1, 4, 2, 5}, true));
    writer.commit();
  }
  NpzReader npz = NpzReader::open(path);
  EXPECT_EQ(npz.path(), path);
  EXPECT_EQ(npz.names(),
            (std::vector<std::string>{"f32", "f64", "i64", "u32", "i32", "scalar", "empty", "gender", "blank",
                                      "unicode", "i8", "u8", "i16", "u16", "u64", "f16", "b1", "bytes", "fortran"}));
  EXPECT_TRUE(npz.contains("f32"));
  EXPECT_TRUE(npz.contains("f32.npy"));
  EXPECT_FALSE(npz.contains("f33"));

  const NpyHeader h = npz.header("f32");
  EXPECT_EQ(h.descr, "<f4");
  EXPECT_EQ(h.shape, (std::vector<uint64_t>{2, 3}));
  EXPECT_EQ(npy_to_float(npz.read("f32"), "f32"), f32);
  EXPECT_EQ(npy_to_double(npz.read("f64"), "f64"), f64);
  EXPECT_EQ(npy_to_int64(npz.read("i64"), "i64"), i64);
  const auto u = npz.read("u32");
  EXPECT_EQ(u.header.descr, "<u4");
  EXPECT_EQ(npy_to_int64(u, "u32"), (std::vector<int64_t>{0, 1, 4294967295, 20907}));
  EXPECT_EQ(npy_to_int64(npz.read("i32"), "i32"), (std::vector<int64_t>{-2147483648LL, 2147483647}));
  const auto s = npz.read("scalar");
  EXPECT_TRUE(s.header.shape.empty());
  EXPECT_EQ(npy_to_double(s, "scalar"), scalar);
  const auto e = npz.read("empty");
  EXPECT_EQ(e.header.shape, (std::vector<uint64_t>{0, 3}));
  EXPECT_TRUE(npy_to_float(e, "empty").empty());
  const auto g = npz.read("gender");
  EXPECT_EQ(g.header.descr, "<U7");
  EXPECT_EQ(npy_to_string(g, "gender"), "neutral");
  EXPECT_EQ(npz.header("blank").descr, "<U1");  // as np.array('')
  EXPECT_EQ(npy_to_string(npz.read("blank"), "blank"), "");
  EXPECT_EQ(npy_to_string(npz.read("unicode"), "unicode"), "h\xc3\xa9llo \xe2\x9c\x93");
  EXPECT_EQ(npz.header("i8").descr, "|i1");
  EXPECT_EQ(npy_to_int64(npz.read("i8"), "i8"), (std::vector<int64_t>{-128, 0, 127}));
  EXPECT_EQ(npy_to_int64(npz.read("u8"), "u8"), (std::vector<int64_t>{0, 255}));
  EXPECT_EQ(npy_to_int64(npz.read("i16"), "i16"), (std::vector<int64_t>{-32768, 32767}));
  EXPECT_EQ(npy_to_int64(npz.read("u16"), "u16"), (std::vector<int64_t>{0, 65535}));
  EXPECT_EQ(npy_to_int64(npz.read("u64"), "u64"), (std::vector<int64_t>{0, 1ll << 62}));
  EXPECT_EQ(npy_to_float(npz.read("f16"), "f16"), (std::vector<float>{1, -2}));
  EXPECT_EQ(npz.header("b1").descr, "|b1");
  EXPECT_EQ(npy_to_int64(npz.read("b1"), "b1"), (std::vector<int64_t>{1, 0, 1}));
  EXPECT_EQ(npy_to_string(npz.read("bytes"), "bytes"), "xy");
  const auto f = npz.read("fortran");
  EXPECT_TRUE(f.header.fortran_order);
  EXPECT_EQ(npy_to_double(f, "fortran"), (std::vector<double>{0, 1, 2, 3, 4, 5}));
}

TEST_P(NpzRoundTrip, LargeMember) {
  const auto path = dir_ / "large.npz";
  std::vector<float> values(3 << 20);
  for (size_t i = 0; i < values.size(); ++i) values[i] = static_cast<float>(i % 1000) * 0.25f;
  {
    NpzWriter writer(path, GetParam());
    writer.add("x", std::vector<uint64_t>{values.size() / 3, 3}, values);
    writer.commit();
  }
  if (GetParam() == NpzCompression::deflate) {
    EXPECT_LT(std::filesystem::file_size(path), values.size());  // 4 bytes a value stored
  }
  NpzReader npz = NpzReader::open(path);
  EXPECT_EQ(npy_to_float(npz.read("x"), "x"), values);
}

INSTANTIATE_TEST_SUITE_P(Compression, NpzRoundTrip, ::testing::Values(NpzCompression::stored, NpzCompression::deflate),
                         [](const auto& test_info) {
                           return test_info.param == NpzCompression::stored ? "stored" : "deflate";
                         });

using NpzWriterTest = TempDir;

TEST_F(NpzWriterTest, RejectsBadArrays) {
  NpzWriter writer(dir_ / "bad.npz");
  const std::vector<float> five(5);
  expect_error_containing(
      [&] {
        writer.add("x", std::vector<uint64_t>{2, 3}, five);
      },
      "bad.npz: array 'x': 5 values for shape (2, 3), which needs 6");
  expect_error_containing(
      [&] {
        writer.add("x", std::vector<uint64_t>{1ull << 40, 1ull << 40}, five);
      },
      "which needs more than 2^64");
  expect_error_containing([&] { writer.add("", std::vector<uint64_t>{5}, five); }, "invalid array name");
  expect_error_containing([&] { writer.add("a/b", std::vector<uint64_t>{5}, five); }, "invalid array name");
  writer.add("x", std::vector<uint64_t>{5}, five);
  expect_error_containing([&] { writer.add("x", std::vector<uint64_t>{5}, five); }, "array 'x': added twice");
  expect_error_containing([&] { writer.add_string("s", "\xff"); }, "the string is not valid UTF-8 (byte 0)");
  expect_error_containing([&] { writer.add_string("s", "ab\xc0\xaf"); }, "not valid UTF-8 (byte 2)");  // overlong '/'
  NpyArray object;
  object.header.type = NpyType::object;
  expect_error_containing([&] { writer.add("o", object); }, "object arrays cannot be written");
  NpyArray short_data = raw_array(NpyType::int16, {4}, std::vector<int16_t>{1, 2});
  expect_error_containing([&] { writer.add("s", short_data); },
                          "4 bytes of data for shape (4,) of int16, which needs 8");
  writer.commit();
  expect_error_containing([&] { writer.add("y", std::vector<uint64_t>{5}, five); }, "already committed");
  expect_error_containing([&] { writer.commit(); }, "already committed");
  expect_error_containing([&] { NpzWriter(dir_ / "none.npz").commit(); }, "no arrays to write");
}

TEST_F(NpzWriterTest, NothingIsLeftWithoutCommit) {
  {
    NpzWriter writer(dir_ / "never.npz", NpzCompression::deflate);
    writer.add("x", std::vector<uint64_t>{1}, std::vector<double>{1});
  }
  EXPECT_TRUE(listing().empty());
}

TEST_F(NpzWriterTest, CommitReplacesAtomicallyAndLeavesNoTemporary) {
  const auto path = dir_ / "motion.npz";
  std::ofstream(path) << "old contents";
  NpzWriter writer(path, NpzCompression::deflate);
  writer.add("trans", std::vector<uint64_t>{2, 3}, std::vector<float>{1, 2, 3, 4, 5, 6});
  writer.commit();
  EXPECT_EQ(listing(), (std::vector<std::string>{"motion.npz"}));
  EXPECT_EQ(npy_to_float(NpzReader::open(path).read("trans"), "trans"), (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST_F(NpzWriterTest, UnwritableDirectoryIsAnErrorNamingThePath) {
  NpzWriter writer(dir_ / "missing" / "out.npz");
  writer.add("x", std::vector<uint64_t>{1}, std::vector<double>{1});
  expect_error_containing([&] { writer.commit(); }, "missing/out.npz");
  EXPECT_EQ(listing(), (std::vector<std::string>{}));
}

// numpy must read what NpzWriter writes without allow_pickle (motion exports for AMASS tools).
TEST_F(NpzWriterTest, NumpyReadsItWithoutPickle) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with numpy is not installed";
  }
  for (auto compression : {NpzCompression::stored, NpzCompression::deflate}) {
    const auto path = dir_ / (compression == NpzCompression::stored ? "stored.npz" : "deflate.npz");
    NpzWriter writer(path, compression);
    writer.add("poses", std::vector<uint64_t>{2, 3}, std::vector<float>{0, 0.5f, 1, 1.5f, 2, 2.5f});
    writer.add("trans", std::vector<uint64_t>{3}, std::vector<double>{1.0 / 3.0, 2, 3});
    writer.add("frame", std::vector<uint64_t>{}, std::vector<int64_t>{-7});
    writer.add("faces", std::vector<uint64_t>{1, 3}, std::vector<uint32_t>{0, 1, 4294967295u});
    writer.add("index", std::vector<uint64_t>{2}, std::vector<int32_t>{-1, 1});
    writer.add("fortran", array_of(NpyType::float64, {2, 3}, std::vector<double>{0, 3, 1, 4, 2, 5}, true));
    writer.add_string("gender", "neutral");
    writer.add_string("surface_model_type", "smplx");
    writer.commit();
    const auto script = dir_ / "check.py";
    std::ofstream(script) << R"(import sys
import numpy as np
with np.load(sys.argv[1], allow_pickle=False) as z:
    assert z.files == ['poses', 'trans', 'frame', 'faces', 'index', 'fortran', 'gender', 'surface_model_type'], z.files
    assert z['poses'].dtype == np.float32 and (z['poses'] == np.arange(6).reshape(2, 3) * 0.5).all()
    assert z['trans'].dtype == np.float64 and z['trans'][0] == 1.0 / 3.0
    assert z['frame'].dtype == np.int64 and z['frame'].shape == () and z['frame'] == -7
    assert z['faces'].dtype == np.uint32 and z['faces'].tolist() == [[0, 1, 4294967295]]
    assert z['index'].dtype == np.int32 and z['index'].tolist() == [-1, 1]
    assert z['fortran'].flags.f_contiguous and (z['fortran'] == np.arange(6).reshape(2, 3)).all()
    assert z['gender'].dtype == np.dtype('<U7') and z['gender'].shape == () and str(z['gender']) == 'neutral'
    assert str(z['surface_model_type']) == 'smplx'
)";
    const std::string command = "/usr/bin/python3 " + script.string() + " " + path.string();
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
  }
}

// ---------------------------------------------------------------------------------------------
// Files numpy wrote (make_hostile_npz.py, ok_*)

class NumpyFile : public ::testing::TestWithParam<std::string> {};

TEST_P(NumpyFile, EveryDtype) {
  NpzReader npz = NpzReader::open(kCorpus / GetParam());
  const std::vector<double> signed_values = {-3, -2, -1, 0, 1, 2};
  const std::vector<double> unsigned_values = {0, 1, 2, 3, 4, 5};
  const std::pair<const char*, const char*> dtypes[] = {
      {"float16", "<f2"}, {"float32", "<f4"}, {"float64", "<f8"}, {"int8", "|i1"},
      {"int16", "<i2"},   {"int32", "<i4"},   {"int64", "<i8"},   {"uint8", "|u1"},
      {"uint16", "<u2"},  {"uint32", "<u4"},  {"uint64", "<u8"},
  };
  for (const auto& [name, descr] : dtypes) {
    const NpyArray a = npz.read(name);
    EXPECT_EQ(a.header.descr, descr);
    EXPECT_EQ(to_string(a.header.type), name);
    EXPECT_EQ(a.header.shape, (std::vector<uint64_t>{2, 3}));
    const bool is_unsigned = name[0] == 'u';
    EXPECT_EQ(npy_to_double(a, name), is_unsigned ? unsigned_values : signed_values) << name;
    const auto floats = npy_to_float(a, name);
    EXPECT_EQ(floats[0], is_unsigned ? 0.0f : -3.0f) << name;
    if (name[0] != 'f') {
      EXPECT_EQ(npy_to_int64(a, name)[5], is_unsigned ? 5 : 2) << name;
    }
  }
  EXPECT_EQ(npy_to_int64(npz.read("bool"), "bool"), (std::vector<int64_t>{1, 0, 1, 0, 1, 0}));
  const NpyArray u8 = npz.read("u8_extremes");
  expect_error_containing([&] { npy_to_int64(u8, "u8_extremes"); },
                          "element 1 is 18446744073709551615, over the int64 range");
  EXPECT_EQ(npy_to_double(u8, "u8")[1], 18446744073709551615.0);
  EXPECT_EQ(npy_to_int64(npz.read("i8_extremes"), "i8"),
            (std::vector<int64_t>{std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max()}));
  const NpyArray scalar = npz.read("scalar");
  EXPECT_TRUE(scalar.header.shape.empty());
  EXPECT_EQ(npy_to_double(scalar, "scalar"), (std::vector<double>{2.5}));
  const NpyArray empty = npz.read("empty");
  EXPECT_EQ(empty.header.shape, (std::vector<uint64_t>{0, 3}));
  EXPECT_TRUE(empty.data.empty());
  EXPECT_EQ(npy_to_string(npz.read("gender"), "gender"), "neutral");
  EXPECT_EQ(npy_to_string(npz.read("unicode"), "unicode"), "h\xc3\xa9llo \xe2\x9c\x93 \xf0\x9f\x98\x80");
  EXPECT_EQ(npy_to_string(npz.read("bytes"), "bytes"), "abc");
  // The pickled dict: recognised from its header, skipped, never unpickled.
  const NpyHeader object = npz.header("joint2num");
  EXPECT_EQ(object.type, NpyType::object);
  EXPECT_EQ(object.descr, "|O");
  const NpyArray skipped = npz.read("joint2num");
  EXPECT_TRUE(skipped.data.empty());
  expect_error_containing([&] { npy_to_float(skipped, "joint2num"); }, "joint2num: is an object array (dtype '|O'");
}

INSTANTIATE_TEST_SUITE_P(Savez, NumpyFile, ::testing::Values("ok_dtypes.npz", "ok_dtypes_deflate.npz"),
                         [](const auto& test_info) { return test_info.param.substr(0, test_info.param.find('.')); });

TEST(NumpyFiles, FortranOrder) {
  for (const char* file : {"ok_fortran.npz", "ok_fortran_deflate.npz"}) {
    NpzReader npz = NpzReader::open(kCorpus / file);
    const NpyArray f = npz.read("f8_2x3x4");
    EXPECT_TRUE(f.header.fortran_order);
    std::vector<double> iota(24);
    for (size_t i = 0; i < iota.size(); ++i) iota[i] = static_cast<double>(i);
    EXPECT_EQ(npy_to_double(f, "f"), iota);
    EXPECT_TRUE(npz.header("i4_2x3").fortran_order);
    EXPECT_EQ(npy_to_int64(npz.read("i4_2x3"), "i"), (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));
    std::vector<float> twelve(12);
    for (size_t i = 0; i < twelve.size(); ++i) twelve[i] = static_cast<float>(i);
    EXPECT_EQ(npy_to_float(npz.read("u2_4x1x3"), "u"), twelve);
    EXPECT_FALSE(npz.header("f4_5").fortran_order);  // numpy writes 1-d arrays as C order
    EXPECT_EQ(npy_to_float(npz.read("f4_5"), "f"), (std::vector<float>{0, 1, 2, 3, 4}));
  }
}

TEST(NumpyFiles, Zip64) {
  NpzReader forced = NpzReader::open(kCorpus / "ok_zip64.npz");
  EXPECT_EQ(forced.names(), (std::vector<std::string>{"stored", "deflated"}));
  EXPECT_EQ(npy_to_double(forced.read("stored"), "s"), (std::vector<double>{0, 1, 2, 3, 4, 5}));
  const auto deflated = npy_to_int64(forced.read("deflated"), "d");
  ASSERT_EQ(deflated.size(), 100u);
  EXPECT_EQ(deflated[99], 99);
  // ZIP64 everywhere: extra fields in the local and central headers, the ZIP64 end records.
  NpzReader full = NpzReader::open(kCorpus / "ok_zip64_full.npz");
  EXPECT_EQ(npy_to_float(full.read("a"), "a"), (std::vector<float>{0, 1, 2, 3}));
  EXPECT_EQ(npy_to_int64(full.read("b"), "b"), (std::vector<int64_t>{1, 2, 3, 4}));
}

TEST(NumpyFiles, FormatVersions) {
  NpzReader npz = NpzReader::open(kCorpus / "ok_versions.npz");
  for (const char* name : {"v1", "v2", "v3"})
    EXPECT_EQ(npy_to_double(npz.read(name), name), (std::vector<double>{0, 1, 2}));
}

TEST(NumpyFiles, DeflatedRandomDataPassesItsCrc) {
  NpzReader npz = NpzReader::open(kCorpus / "ok_random_deflate.npz");
  const auto x = npy_to_double(npz.read("x"), "x");
  ASSERT_EQ(x.size(), 500u);
  for (double v : x) EXPECT_TRUE(std::isfinite(v) && std::abs(v) < 10);
}

TEST(NumpyFiles, PlainNpy) {
  const NpyArray a = read_npy(kCorpus / "ok_plain.npy");
  EXPECT_EQ(npy_to_float(a, "a"), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  expect_error_containing([] { read_npy("/nonexistent/x.npy"); }, "cannot open /nonexistent/x.npy");
}

// ---------------------------------------------------------------------------------------------
// Reader behaviour on bad archives

TEST(NpzReaderTest, MissingMemberListsWhatIsThere) {
  NpzReader npz = NpzReader::open(kCorpus / "ok_zip64.npz");
  const std::string file = (kCorpus / "ok_zip64.npz").string();
  expect_error_containing([&] { npz.read("posedirs"); },
                          file + ": has no member 'posedirs' (it has: stored, deflated)");
  expect_error_containing([&] { npz.header("posedirs"); }, "has no member 'posedirs'");
}

TEST(NpzReaderTest, HeaderInflatesOnlyTheHeader) {
  // The deflate stream is broken three quarters in: reading the header never gets there.
  NpzReader npz = NpzReader::open(kCorpus / "corrupt_deflate.npz");
  const NpyHeader header = npz.header("a");
  EXPECT_EQ(header.shape, (std::vector<uint64_t>{500}));
  expect_error_containing([&] { npz.read("a"); }, "member 'a.npy': corrupt zip data");
}

TEST(NpzReaderTest, MissingFileAndDirectory) {
  expect_error_containing([] { NpzReader::open("/nonexistent/SMPLX_NEUTRAL.npz"); },
                          "cannot open /nonexistent/SMPLX_NEUTRAL.npz: No such file or directory");
  expect_error_containing([] { NpzReader::open(kCorpus); }, "is not a regular file");
}

TEST(NpzReaderTest, IsMovable) {
  NpzReader a = NpzReader::open(kCorpus / "ok_versions.npz");
  NpzReader b = std::move(a);
  EXPECT_EQ(b.names().size(), 3u);
}

// ---------------------------------------------------------------------------------------------
// The hostile corpus: every file gives one toho::Error that starts with its path.

std::vector<std::pair<std::string, std::string>> hostile_cases() {
  std::ifstream in(kCorpus / "cases.json");
  const nlohmann::json table = nlohmann::json::parse(in);
  std::vector<std::pair<std::string, std::string>> cases;
  for (const auto& [file, message] : table.items()) cases.emplace_back(file, message.get<std::string>());
  return cases;
}

// What a loader does: open, then read every member and convert it (strings to text, the rest to numbers).
void read_everything(const std::filesystem::path& path) {
  auto convert = [](const NpyArray& a, const std::string& where) {
    if (a.header.type == NpyType::unicode || a.header.type == NpyType::bytes) {
      npy_to_string(a, where);
    } else {
      npy_to_double(a, where);
    }
  };
  if (path.extension() == ".npy") {
    convert(read_npy(path), path.string());
    return;
  }
  NpzReader npz = NpzReader::open(path);
  for (const auto& name : npz.names()) convert(npz.read(name), path.string() + ": " + name);
}

class HostileNpz : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(HostileNpz, GivesOneClearError) {
  const auto& [file, expected] = GetParam();
  const std::string path = (kCorpus / file).string();
  try {
    read_everything(path);
    FAIL() << path << " was read without an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(expected), std::string::npos) << "message: " << message;
    EXPECT_EQ(message.rfind(path, 0), 0u) << "the message should start with the file: " << message;
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, HostileNpz, ::testing::ValuesIn(hostile_cases()), [](const auto& test_info) {
  std::string name = test_info.param.first;
  for (char& c : name) {
    if (c == '.') c = '_';
  }
  return name;
});

TEST(HostileNpz, CorpusIsComplete) { EXPECT_GE(hostile_cases().size(), 35u); }

TEST(HostileNpz, ValidFilesReadCleanly) {
  for (const auto& entry : std::filesystem::directory_iterator(kCorpus)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ok_", 0) != 0) continue;
    EXPECT_NO_THROW({
      if (entry.path().extension() == ".npy") {
        read_npy(entry.path());
      } else {
        NpzReader npz = NpzReader::open(entry.path());
        for (const auto& member : npz.names()) npz.read(member);
      }
    }) << name;
  }
}

}  // namespace
}  // namespace toho
