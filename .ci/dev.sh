#!/usr/bin/env bash
# One entry point for everything the README's two commands do, and for developers.
#   bash .ci/dev.sh demo      set up, build, render the sample scene into out/
#   bash .ci/dev.sh test      set up, build, run lint and the whole test suite
#   bash .ci/dev.sh build     set up and build wheels + extension zip only
#   bash .ci/dev.sh devbuild  fast in-place build of amrstitch._core (PYTHONPATH=native/python)
#   bash .ci/dev.sh lint      ruff + clang-format checks
#   bash .ci/dev.sh ctest     C++ unit tests (native/tests), debug build with DCHECKs
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD

find_python() {  # find_python 3.13 -> path of an interpreter of that version
    local v=$1 c
    for c in "python$v" "$HOME/.pyenv/versions/$v"*/bin/"python$v" /usr/local/bin/"python$v" \
             /usr/bin/"python$v"; do
        if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys' >/dev/null 2>&1; then
            command -v "$c"; return 0
        fi
    done
    echo "error: Python $v not found (install it, e.g. with pyenv)" >&2
    return 1
}

BUILD_TOOLS=(numpy pybind11 "scikit-build-core>=0.10" ninja cmake pytest)
# venv DIR PYVER PKG... : create DIR once, install packages only when the list changes.
venv() {
    local dir=$1 ver=$2; shift 2
    local stamp="$dir/.amrstitch-deps" want
    want=$(printf '%s\n' "$@" | sort | sha1sum | cut -c1-16)
    if [ ! -x "$dir/bin/python" ]; then
        "$(find_python "$ver")" -m venv "$dir"
    fi
    if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        "$dir/bin/python" -m pip install -q --upgrade pip
        "$dir/bin/python" -m pip install -q "$@"
        echo "$want" >"$stamp"
    fi
}

setup() {
    venv .venv 3.13 "${BUILD_TOOLS[@]}" "bpy==5.2.*" "openimageio>=3" ruff "clang-format==19.*" \
        matplotlib "yt==4.4.*" "distributed>=2024.1"  # distributed: amrstitch[dask] tests
    venv .venv311 3.11 "${BUILD_TOOLS[@]}" "bpy==4.5.*" "openimageio>=3"
}

build_wheels() {
    # Dev builds drop _core*.so into the package folder; never ship those in a wheel.
    rm -f native/python/amrstitch/_core*.so
    mkdir -p dist/wheels
    local py
    for py in .venv/bin/python .venv311/bin/python; do
        rm -f build/wheel-tmp/*.whl
        "$py" -m pip wheel --no-build-isolation --no-deps -q -w build/wheel-tmp ./native
        "$py" .ci/retag_wheel.py build/wheel-tmp/*.whl dist/wheels
    done
    # The freshly built wheel is what Python code and tests import.
    .venv/bin/python -m pip install -q --no-deps --force-reinstall dist/wheels/amrstitch-*cp313*.whl
    .venv311/bin/python -m pip install -q --no-deps --force-reinstall \
        dist/wheels/amrstitch-*cp311*.whl
}

build_extension() {
    .venv/bin/python .ci/build_extension.py
}

devbuild() {
    local py tag
    py=${PYTHON:-.venv/bin/python}
    py="$(cd "$(dirname "$py")" && pwd)/$(basename "$py")"
    tag=$("$py" -c 'import sys; print(f"cp{sys.version_info[0]}{sys.version_info[1]}")')
    cmake -S native -B "build/dev-$tag" -G Ninja -DCMAKE_BUILD_TYPE=Release \
        -DPython_EXECUTABLE="$py" \
        -Dpybind11_DIR="$("$py" -c 'import pybind11; print(pybind11.get_cmake_dir())')" >/dev/null
    cmake --build "build/dev-$tag"
    cp "build/dev-$tag"/_core*.so native/python/amrstitch/
}

lint() {
    .venv/bin/ruff check .
    .venv/bin/ruff format --check .
    git ls-files -co --exclude-standard 'native/src/*.cpp' 'native/src/*.h' \
        'native/tests/*.cpp' 'native/tests/*.h' | xargs .venv/bin/clang-format --dry-run --Werror
}

# GoogleTest for the C++ tests, from Debian (installed once).
ensure_gtest() {
    [ -f /usr/include/gtest/gtest.h ] && return 0
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libgtest-dev >/dev/null
}

# cmake_tests DIR CMAKE_ARGS...: configure (once) and build the C++ tests in build/DIR.
cmake_tests() {
    local dir=build/$1; shift
    ensure_gtest
    cmake -S native -B "$dir" -G Ninja -DAMRSTITCH_TESTS=ON -DAMRSTITCH_DCHECKS=ON "$@" >/dev/null
    cmake --build "$dir" -j 2
}

# The C++ unit tests in a plain debug build (assertions on), through ctest.
ctest_debug() {
    cmake_tests ctest -DCMAKE_BUILD_TYPE=Debug -DAMRSTITCH_MODULE=OFF
    ctest --test-dir build/ctest --output-on-failure -j 2
}

case "${1:-}" in
    demo)
        setup; build_wheels; build_extension
        .venv/bin/python sample_scenes/render_demo.py --out out
        ;;
    test)
        setup; build_wheels; build_extension; lint
        set +e
        .venv/bin/python -m pytest tests "${@:2}"
        rc=$?
        set -e
        [ $rc -eq 5 ] && echo "error: pytest collected no tests" >&2
        exit $rc
        ;;
    build) setup; build_wheels; build_extension ;;
    devbuild) devbuild ;;
    ctest) ctest_debug ;;
    lint) lint ;;
    *) sed -n '2,9p' "$0"; exit 2 ;;
esac
