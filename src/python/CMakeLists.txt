# The Python module: python/travsim (thin Python) + _travsim (this library, pybind11), assembled in
# BUILD/python/travsim so that `PYTHONPATH=BUILD/python /usr/bin/python3 -c "import travsim"` works.
pybind11_add_module(_travsim module.cc)
target_link_libraries(_travsim PRIVATE travsim_app travsim_plan travsim_label travsim_sim travsim_terrain
  nlohmann_json::nlohmann_json travsim_warnings)
set(TRAVSIM_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/travsim)
set_target_properties(_travsim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TRAVSIM_PYTHON_PACKAGE_DIR})
file(GLOB TRAVSIM_PYTHON_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/travsim/*.py)
add_custom_command(TARGET _travsim POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${TRAVSIM_PYTHON_SOURCES} ${TRAVSIM_PYTHON_PACKAGE_DIR}
  COMMENT "travsim Python package in ${TRAVSIM_PYTHON_PACKAGE_DIR}")
