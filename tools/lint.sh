#!/usr/bin/env bash
# clang-tidy and cppcheck over the project's C sources; any finding fails.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
[ -f build/compile_commands.json ] || { echo "lint: run tools/setup.sh first" >&2; exit 1; }
# tracked files and files not yet committed (untracked, not ignored): a new
# effect is linted before its first commit
mapfile -t srcs < <(git ls-files --cached --others --exclude-standard '*.c' | grep -v '^tests/fuzz/' | sort -u)
echo "lint: clang-tidy on ${#srcs[@]} files"
# one clang-tidy per core, a few files each: xargs fails (123) if any of them finds anything
printf '%s\n' "${srcs[@]}" | xargs -P"$(nproc)" -n 6 clang-tidy -p build --quiet --warnings-as-errors='*' 2>/dev/null
echo "lint: cppcheck"
cppcheck --quiet -j"$(nproc)" --error-exitcode=1 --enable=warning,portability,performance \
  --inline-suppr --suppress=missingIncludeSystem --std=c11 \
  -I model -I dbc -I can -I rt -I diag -I tools -I bench "${srcs[@]}"
# clang-format (.clang-format) on the lines this branch changed since it left
# main, not on the whole tree: the tree predates the formatter.
base=$(git merge-base HEAD main 2>/dev/null || git merge-base HEAD origin/main 2>/dev/null || true)
if [ -n "$base" ]; then
  cfd=$(command -v clang-format-diff || command -v clang-format-diff-14 || true)
  [ -n "$cfd" ] || { echo "lint: clang-format-diff missing (install clang-format)" >&2; exit 1; }
  echo "lint: clang-format on the lines changed since $(git rev-parse --short "$base")"
  fmt=$(git diff -U0 "$base" -- '*.c' '*.h' | "$cfd" -p1)
  if [ -n "$fmt" ]; then
    echo "$fmt"
    echo "lint: these changed lines differ from .clang-format (fix: git diff -U0 $base | $cfd -p1 -i)" >&2
    exit 1
  fi
fi
echo "lint: clean"
