# PNGs through OpenCV imgcodecs: its fast path (SUB filter, zlib level 1) writes a 640 x 480 frame
# about twice as fast as GDAL's PNG driver, which filters adaptively.
# OSMesa: the CPU GL that MuJoCo's renderer draws into (off-screen, no display).
find_library(TRAVSIM_OSMESA OSMesa REQUIRED)
# URDF import: urdfdom parses, assimp converts meshes MuJoCo 2.2.2 cannot read (COLLADA, ASCII STL).
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
add_library(travsim_sim
  robot.cc
  world.cc
  controller.cc
  tracks.cc
  drive.cc
  envelope.cc
  trial.cc
  renderer.cc
  urdf_import.cc
  rest_pose.cc
)
target_include_directories(travsim_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(travsim_sim PRIVATE TRAVSIM_MODELS_DIR="${PROJECT_SOURCE_DIR}/models"
  TRAVSIM_INSTALLED_MODELS_DIR="${CMAKE_INSTALL_DATADIR}/travsim/models")
target_link_libraries(travsim_sim
  PUBLIC travsim_terrain mujoco::mujoco
  PRIVATE nlohmann_json::nlohmann_json travsim_opencv ${TRAVSIM_OSMESA} ${urdfdom_LIBRARIES} assimp::assimp travsim_warnings)
target_include_directories(travsim_sim SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
