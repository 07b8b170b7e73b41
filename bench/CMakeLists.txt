add_executable(bench_oracle bench_oracle.cpp)
target_link_libraries(bench_oracle PRIVATE cmg_planner fcl ccd)
