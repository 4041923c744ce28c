# libFuzzer targets (TRAVSIM_FUZZ=ON, clang only): scripts/fuzz.sh configures, builds and runs them.
function(travsim_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

travsim_fuzzer(fuzz_raster travsim_terrain)
travsim_fuzzer(fuzz_robot travsim_sim travsim_terrain)
travsim_fuzzer(fuzz_model travsim_label)
travsim_fuzzer(fuzz_maps travsim_plan travsim_label)
travsim_fuzzer(fuzz_pipeline_config travsim_app)
travsim_fuzzer(fuzz_service travsim_service)
