#pragma once

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace palm::sim::testing {

/// The message of the std::invalid_argument that `fn` must throw (records a failure otherwise).
template <typename Fn>
std::string ErrorOf(Fn fn) {
  try {
    fn();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return {};
}

}  // namespace palm::sim::testing
