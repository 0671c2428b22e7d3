# Google Benchmark programs, BM_<Module>_<Op>/<backend>/<batch>; JSON goes to results/bench/.
add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE nrmf_kernels benchmark::benchmark)

add_executable(bench_fields bench_fields.cpp)
target_link_libraries(bench_fields PRIVATE nrmf_host benchmark::benchmark)
# The one random network of the tests and benchmarks (tests/support/random_net.hpp).
target_include_directories(bench_fields PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bench_fields PRIVATE NRMF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_library bench_library.cpp)
target_link_libraries(bench_library PRIVATE nrmf_host benchmark::benchmark)
target_compile_definitions(bench_library PRIVATE NRMF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(field_values field_values.cpp)
target_link_libraries(field_values PRIVATE nrmf_host)
