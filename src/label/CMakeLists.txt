find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
add_library(travsim_label
  store.cc
  campaign.cc
  learn.cc
  calibration.cc
  maps.cc
  figures.cc
  pose_map.cc
  cluster_jobs.cc
)
target_include_directories(travsim_label PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(travsim_label PRIVATE TRAVSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(travsim_label
  PUBLIC travsim_sim travsim_terrain
  PRIVATE SQLite::SQLite3 travsim_opencv GDAL::GDAL nlohmann_json::nlohmann_json Threads::Threads travsim_warnings)
