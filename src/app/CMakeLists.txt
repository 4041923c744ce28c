# Use cases: what the CLI, the service and scripts run (pipeline, compare, validate, refine). Above plan; below
# service and cli.
find_package(Threads REQUIRED)
add_library(travsim_app
  pipeline.cc
  validate.cc
  refine.cc
  compare.cc
  train_map.cc
  calibrate.cc
  trial.cc
  dataset.cc
)
target_include_directories(travsim_app PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(travsim_app
  PUBLIC travsim_plan travsim_label travsim_sim travsim_terrain
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads travsim_opencv travsim_warnings)
