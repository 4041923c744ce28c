# travsim_common: what every module needs and none owns (one thread pool, atomic files, hashing,
# angles, the InputError base). Depends on nothing of travsim.
find_package(Threads REQUIRED)
# Open MPI (C API) for cluster.cc: campaigns and pose maps across ranks under mpirun; a run without
# mpirun never initialises it.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only: no libmpi_cxx (deprecated C++ bindings)
find_package(MPI REQUIRED COMPONENTS CXX)
add_library(travsim_common STATIC parallel.cc files.cc cluster.cc)
target_include_directories(travsim_common PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(travsim_common PUBLIC Threads::Threads PRIVATE MPI::MPI_CXX travsim_warnings)
