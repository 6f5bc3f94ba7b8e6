#!/usr/bin/env bash
# FORMPURSUIT_STATIC_DEPS (cmake/static_deps.cmake): the formpursuit executable needs none of the
# shared libraries that its static archives replace, and still runs.
#   static_deps_test.sh BINARY PREFIX...   PREFIX: a shared library name prefix (libsundials_, libstdc++, ...)
# Exit 0 when no DT_NEEDED entry of BINARY starts with a PREFIX and `BINARY --version` works.
set -euo pipefail
binary=$1
shift
needed=$(readelf -dW "$binary" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
echo "DT_NEEDED of $binary: $(echo $needed)"
status=0
for lib in $needed; do
  for prefix in "$@"; do
    if [[ "$lib" == "$prefix"* ]]; then
      echo "FAIL: $binary needs $lib, which FORMPURSUIT_STATIC_DEPS links from its archive" >&2
      status=1
    fi
  done
done
version=$("$binary" --version)
[[ "$version" == formpursuit\ * ]] || { echo "FAIL: --version printed '$version'" >&2; status=1; }
exit $status
