cmake_minimum_required(VERSION 3.22)
project(pelvimesh VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PELVIMESH_NATIVE "Optimise for the building machine (-march=native)" ON)
option(PELVIMESH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PELVIMESH_BENCH "Build the benchmarks in bench/ (needs Google Benchmark)" ON)
option(PELVIMESH_TESTS "Build the test suite (needs doctest)" ON)
option(PELVIMESH_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; bash .ci/setup fuzz)" OFF)

# Every dependency is a Debian package found on the system; nothing is fetched.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # reading JSON, wrapped in common/json_read.cpp
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)
add_library(pelvimesh_gmsh_dep INTERFACE)
target_include_directories(pelvimesh_gmsh_dep SYSTEM INTERFACE ${GMSH_INCLUDE_DIR})
target_link_libraries(pelvimesh_gmsh_dep INTERFACE ${GMSH_LIBRARY})

add_compile_options(-Wall -Wextra)
if(PELVIMESH_NATIVE)
  # AVX-512 is left out: g++ 12 reports false -Wmaybe-uninitialized warnings inside its
  # intrinsics with Eigen, and the 2-core machines gain little from it.
  add_compile_options(-march=native -mno-avx512f)
endif()
if(PELVIMESH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PELVIMESH_FUZZ)  # coverage for libFuzzer in every library, ASan + UBSan as for PELVIMESH_SANITIZE
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# Internal invariants are assertions that stay on in every build (STYLE.md habit 8), so no -DNDEBUG
# for our own code; Eigen's own bounds asserts are silenced in optimised builds for speed.
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")
string(REPLACE "-DNDEBUG" "" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
if(CMAKE_BUILD_TYPE MATCHES "Rel")
  add_compile_definitions(EIGEN_NO_DEBUG)
endif()

# One library per folder; dependencies point one way:
#   common <- autodiff <- nn
#   common <- geometry
#   autodiff, geometry <- optim <- recon <- pelvimesh (CLI)
function(pelvimesh_library name folder)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX ".*/recon/cli/.*")
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()  # a folder whose code has not been written yet
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

pelvimesh_library(pelvimesh_common common Eigen3::Eigen TBB::tbb ZLIB::ZLIB nlohmann_json::nlohmann_json)
pelvimesh_library(pelvimesh_autodiff autodiff pelvimesh_common)
pelvimesh_library(pelvimesh_geometry geometry pelvimesh_common nanoflann::nanoflann)
pelvimesh_library(pelvimesh_nn nn pelvimesh_autodiff pelvimesh_geometry)
pelvimesh_library(pelvimesh_optim optim pelvimesh_autodiff pelvimesh_geometry)
pelvimesh_library(pelvimesh_recon recon pelvimesh_optim pelvimesh_nn pelvimesh_gmsh_dep)

# The subcommands are a library (the tests list them); main.cpp only dispatches.
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/recon/cli/*.cpp)
list(FILTER cli_srcs EXCLUDE REGEX ".*/recon/cli/main\\.cpp$")
add_library(pelvimesh_cli STATIC ${cli_srcs})
target_link_libraries(pelvimesh_cli PUBLIC pelvimesh_recon)
target_compile_definitions(pelvimesh_cli PUBLIC PELVIMESH_VERSION="${PROJECT_VERSION}")
add_executable(pelvimesh ${CMAKE_CURRENT_SOURCE_DIR}/recon/cli/main.cpp)
target_link_libraries(pelvimesh PRIVATE pelvimesh_cli)

add_subdirectory(examples)
if(PELVIMESH_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PELVIMESH_BENCH)
  add_subdirectory(bench)
endif()
if(PELVIMESH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
