#pragma once
// The one way tests check an error: the call throws toho::Error and its message contains
// `fragment`, so every test also pins what the user is told.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "toho/error.hpp"

namespace toho::testing {

inline void expect_error_containing(const std::function<void()>& call, const std::string& fragment) {
  try {
    call();
    ADD_FAILURE() << "no error; expected one containing \"" << fragment << "\"";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << "message: " << e.what();
  }
}

}  // namespace toho::testing
