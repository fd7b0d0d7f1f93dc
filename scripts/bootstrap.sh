#!/usr/bin/env bash
# One-command, idempotent setup of hand-grip (issue 2). Called by `make setup`, `make test`, `make demo`.
#
#   1. system packages: libode-dev (ODE 0.16, double precision), a C++ compiler, cmake, pkg-config
#   2. .venv on Python 3.11 with the pinned wheels (requirements/requirements.txt + constraints.txt)
#   3. bridge the ROS 2 wheel gaps (docs/design.md): exported CMake targets re-pointed to this interpreter
#   4. colcon build of hand_grip_msgs (and vendor/tf2_msgs, not a wheel) into install/
#   5. simcore (C++/pybind11) and hand_grip_node installed into .venv
#
# Every step keeps a stamp in .stamps/ with a hash of its inputs, so a second run with nothing
# changed does no work. Set HAND_GRIP_FORCE=1 to redo every step.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
STAMPS="$ROOT/.stamps"
PYTHON_BIN="${HAND_GRIP_PYTHON:-}"
mkdir -p "$STAMPS"

say()  { printf '[bootstrap] %s\n' "$*"; }
fail() { printf '[bootstrap] FAILED at step "%s": %s\n' "$1" "$2" >&2; exit 1; }

# hash_of PATH...: one hash over the contents of the given files and folders (sorted, build output excluded)
hash_of() {
  find "$@" -type f ! -path '*/__pycache__/*' ! -name '*.pyc' ! -path '*.egg-info/*' -print0 2>/dev/null \
    | LC_ALL=C sort -z | xargs -0 sha256sum | sha256sum | cut -d' ' -f1
}
# up_to_date STEP HASH: true when the step last succeeded with these inputs
up_to_date() { [ -z "${HAND_GRIP_FORCE:-}" ] && [ -f "$STAMPS/$1" ] && [ "$(cat "$STAMPS/$1")" = "$2" ]; }
stamp() { printf '%s\n' "$2" > "$STAMPS/$1"; }

# One bootstrap at a time per checkout: concurrent colcon/pip runs would corrupt install/ and .venv.
exec 9>"$STAMPS/.lock"
flock 9 || fail "lock" "could not lock $STAMPS/.lock"

# ---- 1. system packages -------------------------------------------------------------------------
need_apt=()
pkg-config --exists ode 2>/dev/null || need_apt+=(libode-dev)
command -v pkg-config >/dev/null || need_apt+=(pkg-config)
command -v cmake >/dev/null || need_apt+=(cmake)
command -v c++ >/dev/null || need_apt+=(g++)
command -v make >/dev/null || need_apt+=(make)
if [ ${#need_apt[@]} -gt 0 ]; then
  say "installing system packages: ${need_apt[*]}"
  command -v apt-get >/dev/null \
    || fail "system packages" "apt-get not available: install ${need_apt[*]} (ODE 0.16, double precision) yourself, then rerun"
  [ "$(id -u)" = 0 ] || fail "system packages" "not root: run 'sudo apt-get install -y ${need_apt[*]}', then rerun"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || fail "system packages" "apt-get update failed: check the Debian package sources"
  apt-get install -y -qq "${need_apt[@]}" >/dev/null \
    || fail "system packages" "apt-get install ${need_apt[*]} failed: install them yourself, then rerun"
fi
ode_version="$(pkg-config --modversion ode)"
case "$ode_version" in
  0.16*) ;;
  *) say "warning: ODE $ode_version found; hand-grip is tested with ODE 0.16.2" ;;
esac
ode_include="$(pkg-config --variable=includedir ode)"
printf '#include <ode/precision.h>\n#ifndef dDOUBLE\n#error single\n#endif\n' \
  | c++ -fsyntax-only -x c++ -I"$ode_include" $(pkg-config --cflags ode) - 2>/dev/null \
  || fail "system packages" "ODE is built in single precision; hand-grip needs the double-precision libode-dev"

# ---- 2. virtual environment with pinned wheels --------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
  if [ -z "$PYTHON_BIN" ]; then
    for candidate in python3.11 python3; do
      if command -v "$candidate" >/dev/null && "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
        PYTHON_BIN="$candidate"; break
      fi
    done
  fi
  [ -n "$PYTHON_BIN" ] || fail "venv" "Python 3.11 not found (the ROS 2 Jazzy wheels are cp311): install python3.11 or set HAND_GRIP_PYTHON"
  say "creating .venv with $PYTHON_BIN"
  "$PYTHON_BIN" -m venv "$VENV" \
    || fail "venv" "'$PYTHON_BIN -m venv' failed: on Debian install python3.11-venv"
  rm -f "$STAMPS"/*
fi
PY="$VENV/bin/python"
PIP=("$PY" -m pip --disable-pip-version-check --no-input)

h="$(hash_of requirements)"
if up_to_date wheels "$h"; then
  say "wheels up to date"
else
  say "installing pinned wheels (requirements/requirements.txt, constraints.txt)"
  "${PIP[@]}" install -q -c requirements/constraints.txt "pip==$(sed -n 's/^pip==//p' requirements/constraints.txt)" \
    || fail "wheels" "could not install pip; check that the package registry is reachable"
  "${PIP[@]}" install -q -r requirements/requirements.txt -c requirements/constraints.txt \
    || fail "wheels" "pip install failed (see above); check the registry is reachable and constraints.txt pins existing versions"
  rm -f "$STAMPS/cmake-exports" "$STAMPS/msgs" "$STAMPS/simcore" "$STAMPS/hand_grip_node"
  stamp wheels "$h"
fi

# ---- 3. bridge the wheel gaps: CMake exports point to the build machine's interpreter -----------
py_include="$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
np_include="$("$PY" -c 'import numpy; print(numpy.get_include())')"
h="$(printf '%s %s' "$py_include" "$np_include" | sha256sum | cut -d' ' -f1)"
if up_to_date cmake-exports "$h" && ! grep -rqs /opt/python "$VENV/share"/*/cmake/; then
  say "CMake exports up to date"
else
  say "re-pointing exported CMake targets to $py_include and $np_include"
  [ -f "$py_include/Python.h" ] || fail "cmake exports" "no Python.h in $py_include: install the Python 3.11 development headers (python3.11-dev)"
  { grep -rlZ /opt/python "$VENV/share"/*/cmake/ 2>/dev/null || true; } | xargs -0 -r sed -i \
    -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$np_include#g" \
    -e "s#/opt/python/cp311-cp311/include/python3.11#$py_include#g"
  if grep -rqs /opt/python "$VENV/share"/*/cmake/; then
    fail "cmake exports" "paths under /opt/python remain in $VENV/share/*/cmake (a new wheel layout?): $(grep -rhos '/opt/python[^;\" ]*' "$VENV/share"/*/cmake/ | sort -u | head -3 | tr '\n' ' ')"
  fi
  stamp cmake-exports "$h"
fi

# The paths colcon and CMake need (docs/design.md, environment gap 3)
export VIRTUAL_ENV="$VENV" PATH="$VENV/bin:$PATH"
export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"

# ---- 4. interface packages with colcon: hand_grip_msgs and, venv only, tf2_msgs ----------------
# tf2_msgs is no wheel (docs/design.md): vendor/tf2_msgs is its upstream interface package (ros2/geometry2,
# jazzy), built here so the node can publish /tf with upstream's type hash. vendor/COLCON_IGNORE
# keeps a normal Jazzy workspace build from seeing it: there the system's tf2_msgs is used.
h="$(hash_of hand_grip_msgs vendor)"
if up_to_date msgs "$h" && [ -f install/setup.sh ]; then
  say "interface packages up to date"
else
  say "building hand_grip_msgs and tf2_msgs with colcon"
  mkdir -p log
  colcon --log-base log build --base-paths hand_grip_msgs vendor/tf2_msgs --build-base build --install-base install \
      --cmake-args -DPython3_EXECUTABLE="$PY" -DBUILD_TESTING=OFF \
      > log/colcon-msgs.txt 2>&1 || { tail -40 log/colcon-msgs.txt >&2
      fail "interface packages" "colcon build failed (full log: log/colcon-msgs.txt); a missing ament/rosidl package means constraints.txt lacks a build dependency"; }
  stamp msgs "$h"
fi

# ---- 5. simcore and hand_grip_node into the venv ------------------------------------------------
# pip_step STEP HASH WHAT HINT PIP-ARGS...: one pip install, skipped while its inputs are unchanged
pip_step() {
  local step="$1" h="$2" what="$3" hint="$4"; shift 4
  if up_to_date "$step" "$h"; then
    say "$step up to date"
  else
    say "$what"
    "${PIP[@]}" install -q --no-build-isolation --no-deps "$@" || fail "$step" "$hint"
    stamp "$step" "$h"
  fi
}
# simcore packages a copy of config/ at build time, so config changes reinstall it (incrementally)
CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-2}" pip_step simcore "$(hash_of simcore config)" \
  "building simcore (C++17 + ODE + pybind11)" \
  "build failed (see above): check 'pkg-config --cflags --libs ode' and the compiler" \
  --config-settings=build-dir="$ROOT/build/simcore" ./simcore
# editable: only the packaging files matter
pip_step hand_grip_node "$(hash_of hand_grip_node/setup.py hand_grip_node/setup.cfg hand_grip_node/package.xml)" \
  "installing hand_grip_node (editable)" "pip install -e hand_grip_node failed (see above)" \
  -e hand_grip_node

say "ready: source scripts/env.sh to use it"
