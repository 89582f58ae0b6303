#!/usr/bin/env bash
# Build libsim_ik.so beside this script against the pin wheel's Pinocchio and cmeel-eigen's
# Eigen headers. Usage: native/ik/build.sh [PYTHON_WITH_PIN] [PYTHON_WITH_CMEEL_EIGEN]
# Each source is compiled to an object in native/ik/build/ when it (or, for ik_tick.cpp,
# the estimator header it includes) is newer than its object; then they are linked.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
python="${1:-python}"
eigen_python="${2:-$python}"
prefix="$("$python" -c 'import cmeel, sys; print(cmeel.__path__[0] + "/../cmeel.prefix")' 2>/dev/null \
  || "$python" -c 'import pinocchio, pathlib; print(pathlib.Path(pinocchio.__file__).parents[4])')"
prefix="$(cd "$prefix" && pwd)"
eigen_prefix="$("$eigen_python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"] + "/cmeel.prefix")')"
flags=(-std=c++17 -O3 -DNDEBUG -fPIC -fvisibility=hidden -Wno-deprecated-declarations
  -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DBOOST_MPL_LIMIT_LIST_SIZE=30
  -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -I"$eigen_prefix/include/eigen3" -I"$prefix/include")
mkdir -p "$here/build"
objects=()
for source in ik_tick.cpp stabiliser.cpp; do
  object="$here/build/${source%.cpp}.o"
  if [[ ! -f "$object" || "$here/$source" -nt "$object" \
        || ( "$source" == ik_tick.cpp && "$here/estimator.hpp" -nt "$object" ) ]]; then
    g++ "${flags[@]}" -c "$here/$source" -o "$object"
  fi
  objects+=("$object")
done
g++ -shared "${objects[@]}" -o "$here/libsim_ik.so" \
  -L"$prefix/lib" -Wl,-rpath,"$prefix/lib" -lpinocchio_default -lboost_serialization
