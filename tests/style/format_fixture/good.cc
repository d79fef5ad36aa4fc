// A file formatted as the project's .clang-format says.
#include <cstdio>

int Add(int a, int b) {
  return a + b;
}
