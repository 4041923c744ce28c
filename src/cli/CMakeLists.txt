configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/version.h @ONLY)
add_executable(travsim
  main.cc
  cli_common.cc
  frames.cc
  cmd_terrain.cc
  cmd_sim.cc
  cmd_label.cc
  cmd_learn.cc
  cmd_plan.cc
  cmd_render.cc
  cmd_pipeline.cc
  cmd_validate.cc
  cmd_refine.cc
  cmd_serve.cc
  cmd_import.cc
  cmd_poses.cc
)
target_include_directories(travsim PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(travsim PRIVATE travsim_terrain travsim_sim travsim_label travsim_plan travsim_app travsim_service CLI11::CLI11 nlohmann_json::nlohmann_json travsim_warnings)
install(TARGETS travsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The command line only parses flags and prints; -O1 builds its 14 heavy translation units (CLI11,
# JSON) in 2/3 of the time and changes no number (the work runs in the -O3 libraries; no fast-math).
target_compile_options(travsim PRIVATE -O1)
# One translation unit per 7 files (two, for two cores): each file paid ~6 s to compile CLI11's header-only
# code again (129 s of CPU for the 14 files, 38 s so; the demo's build 3 m 30 s -> about 2 m 45 s).
set_target_properties(travsim PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
