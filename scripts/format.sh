#!/usr/bin/env bash
# clang-format over the project's own C++ (lib/, apps/, tests/, examples/; .clang-format at the
# root). Usage: scripts/format.sh          reformat in place
#               scripts/format.sh --check  list the files that differ and exit 1 if any (CI)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
clang_format=${CLANG_FORMAT:-clang-format}
if ! command -v "$clang_format" >/dev/null; then
  echo "format.sh: $clang_format not found (Debian package clang-format)" >&2
  exit 2
fi
mapfile -t files < <(git ls-files -- 'lib/*.cc' 'lib/*.h' 'apps/*.cc' 'apps/*.h' 'tests/*.cc' 'tests/*.h' \
                                      'examples/*.cc' 'examples/*.h')
if [[ "${1:-}" == "--check" ]]; then
  bad=()
  for f in "${files[@]}"; do
    if ! "$clang_format" --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
  done
  if [[ ${#bad[@]} -gt 0 ]]; then
    echo "format.sh: ${#bad[@]} file(s) not formatted (run scripts/format.sh):" >&2
    printf '  %s\n' "${bad[@]}" >&2
    exit 1
  fi
  echo "format.sh: ${#files[@]} files formatted"
else
  "$clang_format" -i "${files[@]}"
fi
