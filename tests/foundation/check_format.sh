#!/bin/sh
# The C and C++ sources follow .clang-format. Skipped (77) where clang-format or
# git is missing, so an unformatted tree can never pass by accident elsewhere.
cd "$1" || exit 1
command -v clang-format >/dev/null 2>&1 || { echo "clang-format not installed"; exit 77; }
git rev-parse --show-toplevel >/dev/null 2>&1 || { echo "not a git checkout"; exit 77; }
files=$(git ls-files '*.c' '*.h' '*.cpp' '*.hpp')
[ -n "$files" ] || { echo "no sources found"; exit 1; }
# shellcheck disable=SC2086
if ! clang-format --dry-run --Werror $files; then
	echo "run: clang-format -i \$(git ls-files '*.c' '*.h' '*.cpp' '*.hpp')"
	exit 1
fi
echo "$(echo "$files" | wc -l) files follow .clang-format"
