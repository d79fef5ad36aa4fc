#pragma once
// palm's version (the project's, CMakeLists.txt) and the git commit the build is from
// ("<12 hex digits>", "-dirty" appended when tracked files differed; "unknown" when built outside
// a git checkout), as recordings and the live view state their origin. Generated at build time by
// nodes/tools/record/version.cmake.

namespace palm::record {

const char* PalmVersion();
const char* PalmCommit();

}  // namespace palm::record
