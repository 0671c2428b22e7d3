# One program per question; each writes config.json, metrics.csv and summary.md under results/.
add_executable(import_accuracy import_accuracy.cpp)
target_link_libraries(import_accuracy PRIVATE nrmf_host)
target_compile_definitions(import_accuracy PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}")

add_executable(derive_alignment derive_alignment.cpp)
target_link_libraries(derive_alignment PRIVATE nrmf_host)
target_compile_definitions(derive_alignment PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(field_quality field_quality.cpp)
target_link_libraries(field_quality PRIVATE nrmf_host)
target_compile_definitions(field_quality PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(denoise_experiment denoise.cpp)
target_link_libraries(denoise_experiment PRIVATE nrmf_host)
target_compile_definitions(denoise_experiment PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(inbetween_experiment inbetween.cpp)
target_link_libraries(inbetween_experiment PRIVATE nrmf_host)
target_compile_definitions(inbetween_experiment PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(generate_experiment generate.cpp)
target_link_libraries(generate_experiment PRIVATE nrmf_host)
target_compile_definitions(generate_experiment PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(fit2d_experiment fit2d.cpp)
target_link_libraries(fit2d_experiment PRIVATE nrmf_host)
target_compile_definitions(fit2d_experiment PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
