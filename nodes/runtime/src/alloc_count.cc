// The counting allocator of a node executable (see CMakeLists.txt: palm_runtime_alloc_count), and
// the hook node::Runtime reads it through (a weak reference there: a binary without this object
// counts nothing).

#include "palm/common/counting_allocator.h"

extern "C" std::uint64_t palm_alloc_thread_count() {
  return palm::core::alloc::Thread();
}
