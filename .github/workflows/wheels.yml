# Release wheels built natively on each platform Blender ships for (cibuildwheel), each
# installed next to that platform's bpy and run against the core tests; then one
# extension zip per platform. The Zig cross builds of `bash .ci/dev.sh release` make the
# same set from one Linux machine; this workflow is the check on real systems (it also
# compiles with MSVC and Apple Clang, warnings as errors).
name: wheels

on:
  push:
    tags: ["v*"]
  workflow_dispatch:

jobs:
  wheels:
    name: ${{ matrix.platform }}
    runs-on: ${{ matrix.os }}
    strategy:
      fail-fast: false
      matrix:
        include:
          - { os: ubuntu-24.04, platform: linux-x64 }
          - { os: ubuntu-24.04-arm, platform: linux-arm64 }
          - { os: macos-14, platform: macos-arm64 }
          - { os: macos-13, platform: macos-x64 }
          - { os: windows-2022, platform: windows-x64 }
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.13"
      - name: Build and test the cp311 and cp313 wheels
        run: python -m pip install "cibuildwheel==3.*" && python -m cibuildwheel native --output-dir wheelhouse
        env:
          CIBW_BUILD: "cp311-* cp313-*"
          CIBW_SKIP: "*-musllinux_*"
          CIBW_ARCHS: native
          CIBW_MANYLINUX_X86_64_IMAGE: manylinux_2_28
          CIBW_MANYLINUX_AARCH64_IMAGE: manylinux_2_28
          MACOSX_DEPLOYMENT_TARGET: "11.0"  # what bpy 4.2's own macOS wheels require
          CIBW_REPAIR_WHEEL_COMMAND_LINUX: >-
            auditwheel repair --plat manylinux_2_28_$(uname -m) -w {dest_dir} {wheel}
          CIBW_TEST_REQUIRES: pytest
          # bpy 4.5 (Python 3.11) or 5.2 (Python 3.13) where the platform has one, then
          # the core tests that need no shared data set.
          CIBW_TEST_COMMAND: python {project}/.ci/ci_test_wheel.py {project}
      - uses: actions/upload-artifact@v4
        with:
          name: wheels-${{ matrix.platform }}
          path: wheelhouse/*.whl

  zips:
    needs: wheels
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.13"
      - uses: actions/download-artifact@v4
        with:
          pattern: wheels-*
          path: dist/wheels
          merge-multiple: true
      - name: One zip per platform, validated by Blender's blender_ext.py
        run: |
          python -m pip install "bpy==5.2.*" pytest pyelftools pefile lief
          python .ci/build_extension.py
          python -m pytest tests/test_wheel_binaries.py -q
      - uses: actions/upload-artifact@v4
        with:
          name: extension-zips
          path: dist/*.zip
