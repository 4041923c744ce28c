include(GoogleTest)

# Real terrain data (third-party, MIT; sources in tests/data/real/README.md), inside the repository so a
# clone with nothing beside it runs every test.
set(TRAVSIM_TEST_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data/real")

function(travsim_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main travsim_warnings ${TRAVSIM_TEST_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    TEST_DATA_DIR="${TRAVSIM_TEST_DATA_DIR}"
    TRAVSIM_EXE="$<TARGET_FILE:travsim>"
    TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

set(TRAVSIM_TEST_LIBS travsim_terrain GDAL::GDAL)
travsim_test(test_terrain
  terrain/test_heightmap.cc
  terrain/test_raster_io.cc
  terrain/test_generators.cc
  terrain/test_features.cc
  terrain/test_geometric_labels.cc)

set(TRAVSIM_TEST_LIBS nlohmann_json::nlohmann_json)
travsim_test(test_cli cli/test_cli.cc)
add_dependencies(test_cli travsim)

set(TRAVSIM_TEST_LIBS travsim_sim travsim_terrain)
travsim_test(test_sim sim/test_world.cc sim/test_regression.cc sim/test_render.cc sim/test_urdf.cc)
add_dependencies(test_sim travsim)

set(TRAVSIM_TEST_LIBS travsim_label travsim_sim travsim_terrain)
travsim_test(test_label label/test_campaign.cc label/test_learn.cc label/test_poses.cc)
add_dependencies(test_label travsim)

set(TRAVSIM_TEST_LIBS travsim_app travsim_plan travsim_label travsim_sim travsim_terrain nlohmann_json::nlohmann_json)
travsim_test(test_plan plan/test_plan.cc plan/test_pipeline.cc)
add_dependencies(test_plan travsim)

set(TRAVSIM_TEST_LIBS travsim_service travsim_plan travsim_label travsim_sim travsim_terrain nlohmann_json::nlohmann_json GDAL::GDAL)
travsim_test(test_service service/test_service.cc)
add_dependencies(test_service travsim)

set(TRAVSIM_TEST_LIBS travsim_app travsim_plan travsim_label travsim_sim travsim_terrain nlohmann_json::nlohmann_json)
travsim_test(test_app app/test_validate.cc app/test_hardening.cc app/test_dataset.cc)
target_link_libraries(test_app PRIVATE GDAL::GDAL)
target_compile_definitions(test_app PRIVATE TRAVSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_app travsim)

# cmake --install and the CPack .deb, each run from outside the build (tests/install/test_install.sh).
add_test(NAME Install.PrefixAndDebRunFromAnyDirectory
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tmp/install)

# report.html in headless Chromium: images load, tables fit a laptop screen, verdict lines on top.
add_test(NAME Report.OpensInChromiumWithEveryImageAndNoOverflow
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report/check_report.sh $<TARGET_FILE:travsim> ${CMAKE_CURRENT_BINARY_DIR}/tmp/report_browser)

# Campaigns and settle under mpirun -n 3: same numbers as one process, kill -9 of a worker or of rank 0
# then --resume, bad usage (tests/cluster/test_mpi.sh). Skips (77) only where mpirun is missing.
add_test(NAME Cluster.MpiCampaignsMatchOneProcessAndSurviveAKilledRank
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_mpi.sh $<TARGET_FILE:travsim> ${CMAKE_CURRENT_BINARY_DIR}/tmp/mpi)
set_tests_properties(Cluster.MpiCampaignsMatchOneProcessAndSurviveAKilledRank PROPERTIES SKIP_RETURN_CODE 77 PROCESSORS 2)

# The Python module against the CLI (pytest, Debian's interpreter; tests/python).
if(TRAVSIM_BUILD_PYTHON)
  add_test(NAME Python.ModuleAgreesWithTheCli
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.ModuleAgreesWithTheCli PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;TRAVSIM_EXE=$<TARGET_FILE:travsim>;TRAVSIM_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp/python")
endif()
