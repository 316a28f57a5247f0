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
clang-tidy -p build --quiet --warnings-as-errors='*' "${srcs[@]}" 2>/dev/null
echo "lint: cppcheck"
cppcheck --quiet --error-exitcode=1 --enable=warning,portability,performance \
  --inline-suppr --suppress=missingIncludeSystem --std=c11 \
  -I model -I dbc -I can -I rt -I tools "${srcs[@]}"
echo "lint: clean"
