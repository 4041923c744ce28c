# travsim_common: what every module needs and none owns (one thread pool, atomic files, hashing,
# angles, the InputError base). Depends on nothing of travsim.
find_package(Threads REQUIRED)
add_library(travsim_common STATIC parallel.cc files.cc)
target_include_directories(travsim_common PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(travsim_common PUBLIC Threads::Threads PRIVATE travsim_warnings)
