find_package(doctest REQUIRED)

# The real third-party data the tests read in place (never copied into the project); the
# environment variable PELVIMESH_SHARED_DATA overrides it at run time (tests/support/shared_data.h).
cmake_path(ABSOLUTE_PATH CMAKE_SOURCE_DIR NORMALIZE OUTPUT_VARIABLE pelvimesh_source_dir)
cmake_path(APPEND pelvimesh_source_dir ".." "shared" "data" OUTPUT_VARIABLE pelvimesh_default_shared_data)
cmake_path(NORMAL_PATH pelvimesh_default_shared_data)
set(PELVIMESH_SHARED_DATA_DIR "${pelvimesh_default_shared_data}" CACHE PATH
    "Folder of the shared real data (default: ../shared/data beside the source tree)")

# tests/support: the shared gradient-check harness and test helpers.
file(GLOB support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(pelvimesh_test_support STATIC ${support_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/doctest_main.cpp)
target_include_directories(pelvimesh_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pelvimesh_test_support PUBLIC pelvimesh_cli doctest::doctest)
target_compile_definitions(pelvimesh_test_support PUBLIC
  PELVIMESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PELVIMESH_SHARED_DATA_DIR="${PELVIMESH_SHARED_DATA_DIR}"
  PELVIMESH_CLI="$<TARGET_FILE:pelvimesh>"
  PELVIMESH_EXAMPLE_MLP="$<TARGET_FILE:example_mlp_regression>")
if(PELVIMESH_SANITIZE)
  target_compile_definitions(pelvimesh_test_support PUBLIC PELVIMESH_SANITIZED)  # tests/support/sanitizers.h
endif()

# One test binary per library folder (mirrored paths), one ctest entry each. A binary with cases
# that need the shared data (the doctest suite "shared_data") gets a second entry,
# <folder>_shared_data, that runs only those: ctest reports it as skipped when the data is absent.
foreach(folder common autodiff geometry nn optim recon cli fuzz)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX ".*/fuzz/main/.*")  # the libFuzzer entries: fuzz/CMakeLists.txt
  if(srcs)
    add_executable(test_${folder} ${srcs})
    list(APPEND PELVIMESH_TEST_TARGETS test_${folder})
    target_link_libraries(test_${folder} PRIVATE pelvimesh_test_support)
    set(needs_data FALSE)
    foreach(src ${srcs})
      file(STRINGS ${src} hits REGEX "needs_shared_data\\(\\)")
      if(hits)
        set(needs_data TRUE)
      endif()
    endforeach()
    if(needs_data)
      add_test(NAME ${folder} COMMAND test_${folder} --test-suite-exclude=shared_data
               WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
      add_test(NAME ${folder}_shared_data COMMAND test_${folder} --test-suite=shared_data
               WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
      set_tests_properties(${folder}_shared_data PROPERTIES TIMEOUT 900
                           SKIP_REGULAR_EXPRESSION "shared data folder .* is absent")
    else()
      add_test(NAME ${folder} COMMAND test_${folder} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    endif()
    set_tests_properties(${folder} PROPERTIES TIMEOUT 900)
  endif()
endforeach()
# ctest -j starts the entries of highest COST first. A fresh build has no timings yet, so without
# these the two longest entries (cli, recon) start last and run one after the other.
set(pelvimesh_test_cost cli 3 recon 2 recon_shared_data 1)
while(pelvimesh_test_cost)
  list(POP_FRONT pelvimesh_test_cost entry cost)
  if(TEST ${entry})
    set_tests_properties(${entry} PROPERTIES COST ${cost})
  endif()
endwhile()
# Tests run the example programs and the CLI as a user would.
foreach(t ${PELVIMESH_TEST_TARGETS})
  add_dependencies(${t} example_mlp_regression pelvimesh)
endforeach()
# The installed package as another project uses it (tests/install/test_install.sh). Not in the
# sanitizer build: the separately built example would lack the sanitizers' runtime.
if(NOT PELVIMESH_SANITIZE)
  add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh
                                ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
  set_tests_properties(install PROPERTIES TIMEOUT 900)
endif()
