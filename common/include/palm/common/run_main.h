#pragma once

// palm's one wrapper of an executable's main: what the program throws becomes one clear line on
// stderr and an exit status, instead of std::terminate.

#include <cstdio>
#include <exception>
#include <functional>

namespace palm::core {

/// Runs `body` and returns its exit status; an exception is printed as "NAME: what" on stderr and
/// gives `error_status` (2 unless the program documents another).
inline int RunMain(const char* name, const std::function<int()>& body, int error_status = 2) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name, e.what());
    return error_status;
  }
}

}  // namespace palm::core
