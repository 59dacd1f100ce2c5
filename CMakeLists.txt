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
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Math (common/statistics.cpp)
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
# g++ 12's basic-block (SLP) vectoriser miscompiles with -march=native on AVX-512 machines (tuned
# for 256-bit vectors): a copy of a recon::FitOptions whose contents it knew got the Laplacian
# and normal weights broadcast from the first (1, 1, 1, 1 for 1, 1, 0, 0; docs/fidelity.md,
# tests/recon/test_fit.cpp). Loop vectorisation stays; Eigen and our SIMD code use intrinsics.
set(PELVIMESH_SAFE_VECTORISE "")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  set(PELVIMESH_SAFE_VECTORISE -fno-tree-slp-vectorize)
  add_compile_options(${PELVIMESH_SAFE_VECTORISE})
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

# One library per folder (recon/ is split by what it links); dependencies point one way:
#   common <- autodiff <- nn
#   common <- geometry <- tetra (the one Gmsh user), phantom
#   autodiff, geometry <- optim <- recon (surface reconstruction: links neither Gmsh nor phantoms)
#   recon, phantom <- train <- evaluate -> tetra
#   recon, phantom, tetra, train, evaluate <- the CLI
# pelvimesh_library(NAME GLOBS... DEPENDS deps...): the sources matching the globs (relative to
# the source tree; FOLDER/** for a folder with its sub-folders) as one static library.
include(GNUInstallDirs)
set(PELVIMESH_LIBRARIES)
function(pelvimesh_library name)
  cmake_parse_arguments(L "" "" "GLOBS;DEPENDS" ${ARGN})
  set(srcs)
  foreach(g ${L_GLOBS})
    if(g MATCHES "/\\*\\*$")  # FOLDER/**: the .cpp files of the folder and its sub-folders
      string(REGEX REPLACE "/\\*\\*$" "" base ${g})
      file(GLOB_RECURSE found CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${base}/*.cpp)
    else()
      file(GLOB found CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${g})
    endif()
    list(APPEND srcs ${found})
  endforeach()
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/pelvimesh>)
    target_link_libraries(${name} PUBLIC ${L_DEPENDS})
  else()  # a folder whose code has not been written yet
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/pelvimesh>)
    target_link_libraries(${name} INTERFACE ${L_DEPENDS})
  endif()
  string(REPLACE "pelvimesh_" "" export_name ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${export_name})
  add_library(pelvimesh::${export_name} ALIAS ${name})
  set(PELVIMESH_LIBRARIES ${PELVIMESH_LIBRARIES} ${name} PARENT_SCOPE)
endfunction()

pelvimesh_library(pelvimesh_common GLOBS common/*.cpp DEPENDS Eigen3::Eigen TBB::tbb ZLIB::ZLIB nlohmann_json::nlohmann_json)
# Boost.Math is header-only and included by common/statistics.cpp alone: a private include path, so
# that neither our headers nor the installed package depend on Boost.
target_include_directories(pelvimesh_common SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
if(PELVIMESH_NATIVE)  # the same instruction set in every program that includes our headers (Eigen's ABI)
  target_compile_options(pelvimesh_common PUBLIC -march=native -mno-avx512f)
endif()
if(PELVIMESH_SAFE_VECTORISE)  # and in every program that includes them (the copies are inline)
  target_compile_options(pelvimesh_common PUBLIC ${PELVIMESH_SAFE_VECTORISE})
endif()
pelvimesh_library(pelvimesh_autodiff GLOBS autodiff/*.cpp DEPENDS pelvimesh_common)
pelvimesh_library(pelvimesh_geometry GLOBS geometry/** DEPENDS pelvimesh_common nanoflann::nanoflann)
pelvimesh_library(pelvimesh_nn GLOBS nn/** DEPENDS pelvimesh_autodiff pelvimesh_geometry)
pelvimesh_library(pelvimesh_optim GLOBS optim/** DEPENDS pelvimesh_autodiff pelvimesh_geometry)
pelvimesh_library(pelvimesh_recon GLOBS recon/*.cpp DEPENDS pelvimesh_optim pelvimesh_nn)
pelvimesh_library(pelvimesh_phantom GLOBS recon/phantom/*.cpp DEPENDS pelvimesh_geometry)
pelvimesh_library(pelvimesh_tetra GLOBS recon/tetra/*.cpp DEPENDS pelvimesh_geometry pelvimesh_gmsh_dep)
pelvimesh_library(pelvimesh_train GLOBS recon/train/** DEPENDS pelvimesh_recon pelvimesh_phantom)
pelvimesh_library(pelvimesh_evaluate GLOBS recon/evaluate/** DEPENDS pelvimesh_train pelvimesh_tetra)

# Where the model is found without configuration (recon/model_location.h).
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/recon/model_location.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PELVIMESH_INSTALL_MODEL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/pelvimesh/models"
  PELVIMESH_SOURCE_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models")

# The subcommands are a library (the tests list them); main.cpp only dispatches.
file(GLOB cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/recon/cli/*.cpp)
list(FILTER cli_srcs EXCLUDE REGEX ".*/recon/cli/main\\.cpp$")
add_library(pelvimesh_cli STATIC ${cli_srcs})
target_link_libraries(pelvimesh_cli PUBLIC pelvimesh_recon pelvimesh_phantom pelvimesh_tetra pelvimesh_train
                                           pelvimesh_evaluate)
target_compile_definitions(pelvimesh_cli PUBLIC PELVIMESH_VERSION="${PROJECT_VERSION}")
add_executable(pelvimesh ${CMAKE_CURRENT_SOURCE_DIR}/recon/cli/main.cpp)
target_link_libraries(pelvimesh PRIVATE pelvimesh_cli)

# Installation (`cmake --install build --prefix P`): the CLI, the bundled model, the libraries with
# their headers, and a CMake package, so that another project can
#   find_package(pelvimesh REQUIRED)  target_link_libraries(app PRIVATE pelvimesh::recon)
# (pelvimesh::recon reconstructs surfaces and links neither Gmsh nor the phantom code; add
# pelvimesh::tetra for tetrahedral meshes, pelvimesh::phantom for the synthetic cohort).
install(TARGETS pelvimesh RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pelvimesh/models
        FILES_MATCHING PATTERN "*.pmw" PATTERN "README.md")
foreach(folder common autodiff geometry nn optim recon)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${folder} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pelvimesh
          FILES_MATCHING PATTERN "*.h" PATTERN "cli" EXCLUDE)
endforeach()
set_target_properties(pelvimesh_gmsh_dep PROPERTIES EXPORT_NAME gmsh_dep)
install(TARGETS ${PELVIMESH_LIBRARIES} pelvimesh_gmsh_dep EXPORT pelvimeshTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT pelvimeshTargets NAMESPACE pelvimesh:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pelvimesh)
include(CMakePackageConfigHelpers)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/pelvimeshConfig.cmake.in CONTENT [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(TBB)
find_dependency(nanoflann)
find_dependency(ZLIB)
find_dependency(nlohmann_json 3)
include("${CMAKE_CURRENT_LIST_DIR}/pelvimeshTargets.cmake")
check_required_components(pelvimesh)
]=] @ONLY)
configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/pelvimeshConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pelvimeshConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pelvimesh)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pelvimeshConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pelvimeshConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pelvimeshConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pelvimesh)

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
