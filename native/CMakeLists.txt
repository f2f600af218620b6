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
find_package(Threads REQUIRED)

# The core: no Python in it. Bindings are a separate layer.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
file(GLOB BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/bindings/*.cpp)

add_library(amrstitch_core STATIC ${CORE_SOURCES})
target_include_directories(amrstitch_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(amrstitch_core PUBLIC Threads::Threads)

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

pybind11_add_module(_core ${BINDING_SOURCES})
target_link_libraries(_core PRIVATE amrstitch_core)
target_compile_options(_core PRIVATE ${AMRSTITCH_WARNINGS})

install(TARGETS _core LIBRARY DESTINATION amrstitch)
