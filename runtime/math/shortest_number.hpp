#pragma once
// Numbers in text as short as they can be and still read back as the same value: what τ specs,
// error messages, the .json export and the request echo print. 1.5 stays "1.5", 0.1f "0.1"
// (not 0.10000000149011612, the double it widens to).
#include <charconv>
#include <string>

namespace toho::runtime {

template <typename T>
std::string shortest_text(T value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

// A float as the double its shortest text reads as: a JSON writer then prints that text, and a
// reader that narrows it to float gets the same float back.
inline double shortest_double(float value) {
  const std::string text = shortest_text(value);
  double out = value;
  std::from_chars(text.data(), text.data() + text.size(), out);
  return out;
}

}  // namespace toho::runtime
