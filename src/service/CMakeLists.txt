# cpp-httplib: Debian ships it as a compiled library with a pkg-config file (no CMake config); its
# compile definitions (OpenSSL, zlib, brotli) must match the library's, so they come from pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
add_library(travsim_service
  job_store.cc
  service.cc
)
target_include_directories(travsim_service PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(travsim_service
  PUBLIC travsim_app travsim_plan travsim_label travsim_sim travsim_terrain PkgConfig::HTTPLIB
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json Threads::Threads travsim_warnings)
# Request handling and JSON, not computation (that is the -O3 app library): -O1 halves its build.
target_compile_options(travsim_service PRIVATE -O1)
