cmake_minimum_required(VERSION 3.20)
project(softmanip VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Reliability builds (docs/reliability.md). SOFTMANIP_WERROR: warnings are errors in softmanip's own
# targets (scripts/ci-sanitize.sh and .ci/run turn it on; third-party headers come in as SYSTEM
# includes, so only our code counts). SOFTMANIP_SANITIZE: a -fsanitize= list such as
# "address,undefined" for every target (UBSan reports abort: -fno-sanitize-recover). SOFTMANIP_FUZZ:
# the libFuzzer targets in fuzz/ (clang only), with the library under ASan and UBSan, and nothing else.
option(SOFTMANIP_WERROR "Treat compiler warnings in softmanip's own targets as errors" OFF)
set(SOFTMANIP_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (empty: none)")
option(SOFTMANIP_FUZZ "Build the libFuzzer targets (fuzz/; clang only) instead of the applications and tests" OFF)
if(SOFTMANIP_FUZZ AND NOT SOFTMANIP_SANITIZE)
  set(SOFTMANIP_SANITIZE "address,undefined")
endif()
if(SOFTMANIP_SANITIZE)
  add_compile_options(-fsanitize=${SOFTMANIP_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=${SOFTMANIP_SANITIZE})
endif()
if(SOFTMANIP_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link) # coverage for libFuzzer in the library too
endif()

# The warning set of every softmanip target: -Wall -Wextra -Wpedantic, errors with SOFTMANIP_WERROR.
function(softmanip_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(SOFTMANIP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# GCC's -Wmaybe-uninitialized gives false positives inside third-party templates instantiated in
# our code (libstdc++'s <regex> automaton, pybind11's Eigen type caster) when the optimizer sees
# less (-O1) or more (sanitizer instrumentation; GCC's manual warns against -Werror with
# sanitizers). For the targets that instantiate them, in those builds only, it stays a warning.
function(softmanip_third_party_maybe_uninitialized target)
  if(SOFTMANIP_WERROR AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND
     (SOFTMANIP_SANITIZE OR CMAKE_BUILD_TYPE STREQUAL "Debug"))
    target_compile_options(${target} PRIVATE -Wno-error=maybe-uninitialized)
  endif()
endfunction()

if(SOFTMANIP_FUZZ)
  set(_softmanip_apps OFF)
else()
  set(_softmanip_apps ON)
endif()
option(SOFTMANIP_BUILD_CLI "Build the softmanip command-line tool" ${_softmanip_apps})
option(SOFTMANIP_BUILD_VIEWER "Build the interactive viewer" ${_softmanip_apps})
if(PROJECT_IS_TOP_LEVEL AND NOT SOFTMANIP_FUZZ)
  set(_softmanip_top ON)
else()
  set(_softmanip_top OFF)
endif()
option(SOFTMANIP_BUILD_TESTS "Build the test suite" ${_softmanip_top})
option(SOFTMANIP_BUILD_BENCH "Build the benchmarks" ${_softmanip_top})

# The Python module (python/, docs/python.md): on when pybind11 and Python 3's development files are
# found. Debian's /usr/bin/python3 is preferred over another python3 on PATH (where numpy, scipy and
# pybind11 are installed by scripts/setup.sh); pass -DPython3_EXECUTABLE=... to choose another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 interpreter")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND AND NOT SOFTMANIP_FUZZ)
  set(softmanip_python_default ON)
else()
  set(softmanip_python_default OFF)
endif()
option(SOFTMANIP_BUILD_PYTHON "Build the Python module (needs pybind11 and Python 3 development files)"
       ${softmanip_python_default})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# CHOLMOD ships no CMake config on Debian: find it by hand.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(softmanip_cholmod INTERFACE)
target_include_directories(softmanip_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(softmanip_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

add_subdirectory(src)
option(SOFTMANIP_BUILD_VALIDATION "Build the physics validation (softmanip_validate)" ${_softmanip_top})
if(SOFTMANIP_BUILD_VALIDATION OR SOFTMANIP_BUILD_TESTS)
  add_subdirectory(validation)
endif()
if(SOFTMANIP_BUILD_CLI)
  add_subdirectory(apps/cli)
endif()
if(SOFTMANIP_BUILD_VIEWER)
  add_subdirectory(apps/viewer)
endif()
if(SOFTMANIP_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "SOFTMANIP_BUILD_PYTHON needs pybind11 (Debian: pybind11-dev) and python3-dev")
  endif()
  add_subdirectory(python)
endif()
if(SOFTMANIP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SOFTMANIP_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
if(SOFTMANIP_FUZZ)
  add_subdirectory(fuzz)
endif()
