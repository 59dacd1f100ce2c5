find_package(doctest REQUIRED)

# tests/support: the shared gradient-check harness and test helpers.
file(GLOB support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(pelvimesh_test_support STATIC ${support_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/doctest_main.cpp)
target_include_directories(pelvimesh_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pelvimesh_test_support PUBLIC pelvimesh_cli doctest::doctest)
target_compile_definitions(pelvimesh_test_support PUBLIC
  PELVIMESH_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PELVIMESH_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  PELVIMESH_CLI="$<TARGET_FILE:pelvimesh>"
  PELVIMESH_EXAMPLE_MLP="$<TARGET_FILE:example_mlp_regression>")

# One test binary per library folder (mirrored paths), one ctest entry each.
foreach(folder common autodiff geometry nn optim recon cli)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(srcs)
    add_executable(test_${folder} ${srcs})
    list(APPEND PELVIMESH_TEST_TARGETS test_${folder})
    target_link_libraries(test_${folder} PRIVATE pelvimesh_test_support)
    add_test(NAME ${folder} COMMAND test_${folder} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(${folder} PROPERTIES TIMEOUT 900)
  endif()
endforeach()
# Tests run the example programs and the CLI as a user would.
foreach(t ${PELVIMESH_TEST_TARGETS})
  add_dependencies(${t} example_mlp_regression pelvimesh)
endforeach()
