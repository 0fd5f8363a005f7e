cmake_minimum_required(VERSION 3.25)
project(chromasweep VERSION 0.1.0 DESCRIPTION "Which colour space finds my object best?" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CHROMASWEEP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CHROMASWEEP_BENCH "Build the benchmarks in bench/" ON)
option(CHROMASWEEP_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; make fuzz)" OFF)

# Warnings for the project's own targets only.
add_library(chromasweep_warnings INTERFACE)
target_compile_options(chromasweep_warnings INTERFACE -Wall -Wextra -Wshadow -Wpedantic)
# GCC 12 reports -Wrestrict on plain std::string assignments and concatenations
# at -O2 and above (GCC bug 105329, fixed in 13): noise, not our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(chromasweep_warnings INTERFACE -Wno-restrict)
endif()

if(CHROMASWEEP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CHROMASWEEP_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14, as make fuzz does")
  endif()
  # Coverage for libFuzzer everywhere, ASan and UBSan to turn bugs into crashes.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(CHROMASWEEP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
find_package(OpenCVComponents REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(embree 3 REQUIRED)
# zstd: the labelled-image codec (stages/image.hpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# Executables land at the top of the build tree: build/chromasweep.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")

add_subdirectory(stages)
add_subdirectory(db)
add_subdirectory(pipeline)

enable_testing()
add_subdirectory(tests)
if(CHROMASWEEP_BENCH)
  add_subdirectory(bench)
endif()
