find_package(Threads REQUIRED)
add_library(travsim_terrain
  heightmap.cc
  raster_io.cc
  generators.cc
  features.cc
  geometric_labels.cc
)
target_include_directories(travsim_terrain PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(travsim_terrain
  PUBLIC Eigen3::Eigen travsim_common
  PRIVATE GDAL::GDAL Threads::Threads travsim_warnings)
