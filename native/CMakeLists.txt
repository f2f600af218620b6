cmake_minimum_required(VERSION 3.18)
project(amrstitch LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(AMRSTITCH_WERROR "Treat compiler warnings as errors" ON)
option(AMRSTITCH_MODULE "Build the Python extension module _core" ON)

# Test and sanitizer builds (.ci/dev.sh ctest / sanitize); the wheel build leaves all off.
option(AMRSTITCH_TESTS "Build the C++ unit tests in tests/ (run with ctest)" OFF)
option(AMRSTITCH_DCHECKS "Enable the AMRSTITCH_DCHECK assertions (core/check.h)" OFF)
set(AMRSTITCH_SANITIZE "" CACHE STRING "Sanitizers for every target: address;undefined or thread")
if(AMRSTITCH_SANITIZE)
  list(JOIN AMRSTITCH_SANITIZE "," _sanitizers)
  # Abort on the first UBSan report so that a finding fails the test that hit it.
  add_compile_options(-fsanitize=${_sanitizers} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${_sanitizers})
endif()

if(AMRSTITCH_MODULE)
  if(CMAKE_CROSSCOMPILING)
    # Cross builds (.ci/build_wheels.py) have no interpreter of the target: its headers
    # (Python_INCLUDE_DIR), on Windows its import library (Python_LIBRARY), and the module
    # suffix from SKBUILD_SOABI.
    find_package(Python 3.11 REQUIRED COMPONENTS Development.Module)
    set(PYBIND11_USE_CROSSCOMPILING ON)
  else()
    find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
endif()
find_package(Threads REQUIRED)

# The core: no Python in it. Bindings are a separate layer.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
file(GLOB BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/bindings/*.cpp)

add_library(amrstitch_core STATIC ${CORE_SOURCES})
target_include_directories(amrstitch_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(amrstitch_core PUBLIC Threads::Threads)
if(AMRSTITCH_DCHECKS)
  target_compile_definitions(amrstitch_core PUBLIC AMRSTITCH_ENABLE_DCHECK)
endif()

if(MSVC)
  set(AMRSTITCH_WARNINGS /W4 /permissive-)
  if(AMRSTITCH_WERROR)
    list(APPEND AMRSTITCH_WARNINGS /WX)
  endif()
else()
  set(AMRSTITCH_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
  if(AMRSTITCH_WERROR)
    list(APPEND AMRSTITCH_WARNINGS -Werror)
  endif()
endif()
target_compile_options(amrstitch_core PRIVATE ${AMRSTITCH_WARNINGS})
if(NOT MSVC)
  # No fused multiply-adds the source does not write: every build, whatever instructions
  # it may use (arm64 contracts by default), computes the same values, and the batched
  # samples (sample_batch.h) those of integrate_box.
  # MSVC does not contract by default.
  target_compile_options(amrstitch_core PUBLIC -ffp-contract=off)
endif()

if(AMRSTITCH_MODULE)
  pybind11_add_module(_core ${BINDING_SOURCES})
  target_link_libraries(_core PRIVATE amrstitch_core)
  target_compile_options(_core PRIVATE ${AMRSTITCH_WARNINGS})
  install(TARGETS _core LIBRARY DESTINATION amrstitch)
endif()

if(AMRSTITCH_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp)
  add_executable(amrstitch_tests ${TEST_SOURCES})
  target_link_libraries(amrstitch_tests PRIVATE amrstitch_core GTest::gtest GTest::gtest_main)
  target_compile_options(amrstitch_tests PRIVATE ${AMRSTITCH_WARNINGS})
  gtest_discover_tests(amrstitch_tests DISCOVERY_MODE PRE_TEST)
endif()
