# The examples build inside the project, or on their own against an installed pelvimesh
# (cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX), which the tests do.
if(NOT TARGET pelvimesh::recon)
  cmake_minimum_required(VERSION 3.22)
  project(pelvimesh_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(pelvimesh REQUIRED)
endif()

add_executable(example_mlp_regression mlp_regression.cpp)
target_link_libraries(example_mlp_regression PRIVATE pelvimesh::autodiff)
add_executable(example_reconstruct_organ reconstruct_organ.cpp)
target_link_libraries(example_reconstruct_organ PRIVATE pelvimesh::recon)
