#!/usr/bin/env bash
# One entry point for everything the README's two commands do, and for developers.
#   bash .ci/dev.sh demo      set up, build, render the sample scene into out/
#   bash .ci/dev.sh test      set up, build, lint, the whole test suite, then sanitize + fuzz
#   bash .ci/dev.sh build     set up and build wheels + extension zip only
#   bash .ci/dev.sh release   wheels and zips for every platform, checked, and the core tests
#                             on the linux-arm64 wheel under qemu (slow: see README)
#   bash .ci/dev.sh emulate   only those emulated aarch64 core tests (after `release`)
#   bash .ci/dev.sh devbuild  fast in-place build of amrstitch._core (PYTHONPATH=native/python)
#   bash .ci/dev.sh lint      ruff + clang-format checks
#   bash .ci/dev.sh ctest     C++ unit tests (native/tests), debug build with DCHECKs
#   bash .ci/dev.sh sanitize  C++ tests + core Python tests under ASan/UBSan, C++ tests under TSan
#   bash .ci/dev.sh fuzz      each reader's fuzz target, AMRSTITCH_FUZZ_RUNS inputs (2500)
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
# Zig compiles the portable wheels; auditwheel checks and tags them; the parsers read
# the built binaries' headers (tests/test_wheel_binaries.py).
WHEEL_TOOLS=("ziglang==0.17.*" "auditwheel==6.*" patchelf "wheel>=0.43" pyelftools pefile lief)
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
    venv .venv 3.13 "${BUILD_TOOLS[@]}" "${WHEEL_TOOLS[@]}" "bpy==5.2.*" "openimageio>=3" ruff \
        "clang-format==19.*" matplotlib "yt==4.4.*" atheris "distributed>=2024.1"  # distributed: amrstitch[dask] tests
    venv .venv311 3.11 "${BUILD_TOOLS[@]}" "bpy==4.5.*" "openimageio>=3"
    # The manifest's minimum, Blender 4.2 LTS: the add-on tests that it supports run there too.
    venv .venv42 3.11 numpy "bpy==4.2.*" "openimageio>=3"
}

build_wheels() {  # build_wheels [TARGETS]: linux-x64 (default), a comma list, or all
    .venv/bin/python .ci/build_wheels.py --targets "${1:-linux-x64}"
    # The freshly built wheel is what Python code and tests import.
    .venv/bin/python -m pip install -q --no-deps --force-reinstall \
        dist/wheels/amrstitch-*-cp313-*manylinux_2_28_x86_64.whl
    .venv311/bin/python -m pip install -q --no-deps --force-reinstall \
        dist/wheels/amrstitch-*-cp311-*manylinux_2_28_x86_64.whl
}

# qemu-user runs the aarch64 wheel's tests on this x86_64 machine (installed once).
ensure_qemu() {
    command -v qemu-aarch64 >/dev/null && return 0
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-user >/dev/null
}

emulate() {
    ensure_qemu
    .venv/bin/python .ci/emulated_tests.py "$@"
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
    # What the wheel build generates from the one version in blender_manifest.toml.
    sed -n 's/^version = "\(.*\)"$/"""Written by the build from blender_manifest.toml'"'"'s version."""\n\n__version__ = "\1"/p' \
        blender_manifest.toml >native/python/amrstitch/_version.py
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

pybind11_dir() { .venv/bin/python -c 'import pybind11; print(pybind11.get_cmake_dir())'; }

# AddressSanitizer + UndefinedBehaviorSanitizer (-O1, DCHECKs on): the C++ tests, then
# the core Python tests (not the Blender ones) on the sanitized _core. Python itself is
# not instrumented, so libasan is preloaded and leak checking is off for it. ASan makes
# them ~4.5x slower; to keep CI short, the line-continuity test (half of their time,
# Mesh.sample in loops) runs on two of its seven layouts here.
# The address-space-limit test cannot run under ASan (its shadow memory needs far more
# address space than the limit allows); it runs in the plain pytest step.
ASAN_DESELECT="not (test_no_jump_along_lines_through_level_boundaries and \
(deep or mixed_2_4 or lshape_r3 or lshape_r4 or touching)) and \
not test_threads_that_cannot_start_fall_back_to_fewer"
asan() {
    cmake_tests asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
        -DAMRSTITCH_SANITIZE="address;undefined" -DPython_EXECUTABLE="$ROOT/.venv/bin/python" \
        -Dpybind11_DIR="$(pybind11_dir)"
    ctest --test-dir build/asan --output-on-failure -j 2
    local pkg=build/asan/python
    rm -rf "$pkg" && mkdir -p "$pkg"
    cp -r native/python/amrstitch "$pkg"/ && rm -f "$pkg"/amrstitch/_core*.so
    cp build/asan/_core*.so "$pkg"/amrstitch/
    local tests rc=0 log=$ROOT/build/asan/report
    tests=$(grep -L 'blender_harness\|import bpy' tests/test_*.py)
    rm -f "$log".*
    (
        # libstdc++ too: ASan wraps __cxa_throw and must find it when it starts.
        LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libstdc++.so)"
        # Reports go to files: pytest's capture would swallow them when ASan aborts.
        export LD_PRELOAD ASAN_OPTIONS=detect_leaks=0:log_path=$log \
            UBSAN_OPTIONS=print_stacktrace=1:log_path=$log PYTHONPATH="$pkg"
        .venv/bin/python -c "import amrstitch._core as c; assert '$pkg/' in c.__file__, c.__file__"
        # shellcheck disable=SC2086  # one word per test file
        .venv/bin/python -m pytest -q -p no:cacheprovider $tests -k "$ASAN_DESELECT"
    ) || rc=$?
    if compgen -G "$log.*" >/dev/null; then
        cat "$log".* >&2
        echo "error: AddressSanitizer/UBSan reports above (build/asan/report.*)" >&2
        rc=1
    fi
    return $rc
}

# ThreadSanitizer: the C++ tests, among them a 4-thread render equal to a 1-thread one,
# a cancel from another thread and concurrent first use of the mesh (test_threads.cpp).
tsan() {
    cmake_tests tsan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
        -DAMRSTITCH_SANITIZE=thread -DAMRSTITCH_MODULE=OFF
    TSAN_OPTIONS=halt_on_error=1 ctest --test-dir build/tsan --output-on-failure -j 2
}

# The readers' fuzz targets (tests/fuzz/README.md) on the installed wheel, each for a
# fixed number of inputs from a fixed seed (the same inputs every run, so CI does not go
# red by chance; ~20 s each on 2 cores) and at most 60 s. A finding fails the step and
# leaves its input in build/fuzz/<target>/.
fuzz() {
    local t runs=${AMRSTITCH_FUZZ_RUNS:-2500}
    mkdir -p build/fuzz
    rm -rf build/fuzz/*/corpus  # start from the seeds, as a fresh CI clone does
    for t in plotfile amrclaw_ascii amrclaw_binary npz; do
        if ! .venv/bin/python tests/fuzz/run.py "$t" --runs "$runs" --seed 1 --seconds 60 \
            --work build/fuzz >"build/fuzz/$t.log" 2>&1; then
            tail -n 60 "build/fuzz/$t.log" >&2
            echo "error: fuzz target $t found a bug; its input is in build/fuzz/$t/" >&2
            return 1
        fi
        echo "fuzz $t: $(tr -d ' \n' <"build/fuzz/$t/outcomes.json")" \
            "$(grep -o 'Done [0-9]* runs in [0-9]* second' "build/fuzz/$t.log")"
    done
}

# What `test` runs after pytest, each step in its own process (so set -e holds there),
# with the seconds it took.
extra_checks() {
    local step t0 failed=0
    for step in sanitize fuzz; do
        t0=$SECONDS
        bash "$ROOT/.ci/dev.sh" "$step" || failed=1
        echo "dev.sh $step: $((SECONDS - t0)) s"
    done
    return $failed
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
        [ $rc -eq 5 ] && echo "error: pytest collected no tests" >&2
        extra_checks || { [ $rc -ne 0 ] || rc=1; }
        exit $rc
        ;;
    build) setup; build_wheels; build_extension ;;
    release)
        setup; build_wheels all; build_extension
        .venv/bin/python -m pytest tests/test_wheel_binaries.py tests/test_version.py -q
        emulate
        ;;
    emulate) emulate "${@:2}" ;;
    devbuild) devbuild ;;
    ctest) ctest_debug ;;
    sanitize) asan; tsan ;;
    asan) asan ;;
    tsan) tsan ;;
    fuzz) fuzz ;;
    lint) lint ;;
    *) sed -n '2,12p' "$0"; exit 2 ;;
esac
