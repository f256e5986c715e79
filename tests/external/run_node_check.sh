#!/usr/bin/env bash
# Runs a Node.js check of tests/external/ (its npm packages installed by `./quadsmc test` with
# `npm ci`). Exit 77 (ctest: skipped) with the reason when Node.js or the packages are missing.
# Usage: run_node_check.sh SCRIPT.mjs ARGS...
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
if ! command -v node > /dev/null 2>&1; then
  echo "SKIP: Node.js not installed (the external checks need node and npm)"
  exit 77
fi
for pkg in @foxglove/omgidl-parser @foxglove/omgidl-serialization @mcap/core @mcap/nodejs @mcap/support; do
  if [ ! -d "$here/node_modules/$pkg" ]; then
    echo "SKIP: npm package $pkg missing: (cd tests/external && npm ci) — ./quadsmc test does it"
    exit 77
  fi
done
exec node "$here/$1" "${@:2}"
