#!/usr/bin/env bash
# Every C++ file git tracks or would track (untracked but not ignored: a new file before its
# `git add`) is as clang-format (.clang-format) would write it. `--fix` rewrites them.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files --cached --others --exclude-standard '*.h' '*.cc' | grep -v '^third_party/')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  echo "check-format: formatted ${#files[@]} files"
  exit 0
fi
# one process for all files: it names each file and line that differs
if ! clang-format --dry-run -Werror "${files[@]}" 2> /tmp/check-format.$$; then
  grep -E '^[^ ]+:[0-9]+:[0-9]+: error' /tmp/check-format.$$ | cut -d: -f1 | sort -u | sed 's/^/check-format: not clang-formatted: /' >&2
  rm -f /tmp/check-format.$$
  echo "check-format: run scripts/check-format.sh --fix" >&2
  exit 1
fi
rm -f /tmp/check-format.$$
echo "check-format: ${#files[@]} files formatted"
