// `--help` of a palm fuzzer: libFuzzer ignores flags that start with "--" and starts fuzzing, so a
// user's `--help` would run until stopped. LLVMFuzzerInitialize (called by libFuzzer before it
// parses its own flags) answers it with a usage text and exit 0; every other argument is
// libFuzzer's. Compiled into every target by palm_add_fuzzer (cmake/palm_fuzz.cmake).

#include <cstdio>
#include <cstdlib>
#include <cstring>

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  for (int i = 1; i < *argc; ++i) {
    if (std::strcmp((*argv)[i], "--help") != 0) continue;
    const char* slash = std::strrchr((*argv)[0], '/');
    const char* name = slash != nullptr ? slash + 1 : (*argv)[0];
    std::printf(
        "usage: %s [libFuzzer flags] [CORPUS_DIR...]\n"
        "A libFuzzer target of palm (ctest -L fuzz runs it on its committed corpus).\n"
        "  -max_total_time=N   stop after N seconds\n"
        "  -runs=N             stop after N inputs\n"
        "  -artifact_prefix=P  where a crashing input is written\n"
        "  -help=1             libFuzzer's own flags, every one\n"
        "  --help              this text\n",
        name);
    std::exit(0);
  }
  return 0;
}
