#!/usr/bin/env bash
# Build libsim_active_set.so (the position QP's active-set kernel) beside this script.
# Plain C, no dependencies. Usage: native/qp/build.sh [CC]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
"${1:-cc}" -std=c99 -O2 -fPIC -shared -fvisibility=hidden \
  "$here/active_set.c" -o "$here/libsim_active_set.so" -lm
