# Google Benchmark programs, BM_<Module>_<Op>/<backend>/<batch>; JSON goes to results/bench/.
add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE nrmf_kernels benchmark::benchmark)

add_executable(bench_fields bench_fields.cpp)
target_link_libraries(bench_fields PRIVATE nrmf_kernels benchmark::benchmark)
