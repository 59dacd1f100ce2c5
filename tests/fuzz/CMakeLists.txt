# libFuzzer harnesses (bash .ci/setup fuzz [SECONDS]); configured with -DPELVIMESH_FUZZ=ON and
# clang, which the top-level CMakeLists.txt then builds with coverage + ASan + UBSan.
# fuzz_<target>: one executable per target of fuzz_target.h; pelvimesh_fuzz_seeds writes the
# seed corpus; fuzz_all builds them all.
set(fuzz_targets gzip nifti stl obj ply off vtk param_file model_config json training_set)

# The training set reader is compiled in alone (it needs only common/), not the training library.
add_library(pelvimesh_fuzz_targets OBJECT fuzz_target.cpp targets_io.cpp targets_model.cpp targets_train.cpp
            ${CMAKE_SOURCE_DIR}/recon/train/training_set.cpp)
target_include_directories(pelvimesh_fuzz_targets PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(pelvimesh_fuzz_targets PUBLIC pelvimesh_geometry pelvimesh_nn)

add_custom_target(fuzz_all)
foreach(t ${fuzz_targets})
  add_executable(fuzz_${t} main/libfuzzer_entry.cpp $<TARGET_OBJECTS:pelvimesh_fuzz_targets>)
  target_compile_definitions(fuzz_${t} PRIVATE PELVIMESH_FUZZ_TARGET_NAME="${t}")
  target_link_libraries(fuzz_${t} PRIVATE pelvimesh_fuzz_targets)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all fuzz_${t})
endforeach()

add_executable(pelvimesh_fuzz_seeds main/write_seeds.cpp seeds.cpp)
target_include_directories(pelvimesh_fuzz_seeds PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(pelvimesh_fuzz_seeds PRIVATE pelvimesh_geometry pelvimesh_nn)
add_dependencies(fuzz_all pelvimesh_fuzz_seeds)
