#!/usr/bin/env bash
# Checks that every C++ file of a tree is formatted as its .clang-format says.
#   bash tests/style/check_format.sh ROOT [CLANG_FORMAT]
# ROOT is a git checkout (its tracked *.h, *.cc, *.cpp are checked) or a plain folder (every such
# file under it). Prints each file that clang-format would change and how many; exit 1 if any.
# Fix a tree with: git ls-files '*.h' '*.cc' '*.cpp' | xargs clang-format-14 -i
set -euo pipefail
root="$(cd "$1" && pwd)"
clang_format="${2:-clang-format-14}"
command -v "$clang_format" >/dev/null || { echo "check_format: $clang_format not found" >&2; exit 2; }
cd "$root"
if git -C "$root" rev-parse --show-toplevel 2>/dev/null | grep -qx "$root"; then
  mapfile -t files < <(git ls-files -- '*.h' '*.cc' '*.cpp' | grep -v '^tests/style/format_fixture/')
else
  mapfile -t files < <(find . -type f \( -name '*.h' -o -name '*.cc' -o -name '*.cpp' \) | sort)
fi
bad=0
for f in "${files[@]}"; do
  if ! "$clang_format" --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "$f"
    bad=$((bad + 1))
  fi
done
echo "check_format: ${#files[@]} files, $bad not formatted"
[ "$bad" -eq 0 ]
