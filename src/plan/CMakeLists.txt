find_package(ompl REQUIRED)
find_package(Boost REQUIRED COMPONENTS serialization filesystem system)
add_library(travsim_plan
  graph.cc
  continuous.cc
  route.cc
)
target_include_directories(travsim_plan PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(travsim_plan SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(travsim_plan
  PUBLIC travsim_label travsim_sim travsim_terrain
  PRIVATE ${OMPL_LIBRARIES} Boost::serialization Boost::filesystem Boost::system nlohmann_json::nlohmann_json travsim_warnings)
