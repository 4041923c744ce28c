find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
# Debian splits OpenCV per module and ships the CMake config only with the full libopencv-dev; the
# four modules travsim uses are found directly instead of pulling in all of OpenCV.
find_path(TRAVSIM_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(travsim_opencv INTERFACE)
target_include_directories(travsim_opencv SYSTEM INTERFACE ${TRAVSIM_OPENCV_INCLUDE})
foreach(module core ml imgproc imgcodecs)
  find_library(TRAVSIM_OPENCV_${module} opencv_${module} REQUIRED)
  target_link_libraries(travsim_opencv INTERFACE ${TRAVSIM_OPENCV_${module}})
endforeach()
add_library(travsim_label
  store.cc
  campaign.cc
  learn.cc
  calibration.cc
  maps.cc
  figures.cc
  pose_map.cc
)
target_include_directories(travsim_label PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(travsim_label PRIVATE TRAVSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(travsim_label
  PUBLIC travsim_sim travsim_terrain
  PRIVATE SQLite::SQLite3 travsim_opencv GDAL::GDAL nlohmann_json::nlohmann_json Threads::Threads travsim_warnings)
