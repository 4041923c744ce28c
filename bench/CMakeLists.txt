add_executable(bench_terrain bench_terrain.cc)
target_link_libraries(bench_terrain PRIVATE travsim_terrain benchmark::benchmark travsim_warnings)

add_executable(bench_sim bench_sim.cc)
target_link_libraries(bench_sim PRIVATE travsim_sim benchmark::benchmark travsim_warnings)

add_executable(bench_label bench_label.cc)
target_link_libraries(bench_label PRIVATE travsim_label benchmark::benchmark travsim_warnings)

find_package(Boost REQUIRED COMPONENTS graph)
add_executable(bench_plan bench_plan.cc)
target_link_libraries(bench_plan PRIVATE travsim_plan Boost::graph benchmark::benchmark travsim_warnings)

add_executable(bench_app bench_app.cc)
target_link_libraries(bench_app PRIVATE travsim_app benchmark::benchmark travsim_warnings)

# Under mpirun only (rank 0 coordinates fake instant trials): mpirun --oversubscribe -n 3 bench_cluster
add_executable(bench_cluster bench_cluster.cc)
target_link_libraries(bench_cluster PRIVATE travsim_label travsim_warnings)
