# One program per question; each writes config.json, metrics.csv and summary.md under results/.
function(nrmf_experiment name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE nrmf_host)
  target_compile_definitions(${name} PRIVATE NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

nrmf_experiment(import_accuracy import_accuracy.cpp)
nrmf_experiment(derive_alignment derive_alignment.cpp)
nrmf_experiment(field_quality field_quality.cpp)
nrmf_experiment(denoise_experiment denoise.cpp)
nrmf_experiment(inbetween_experiment inbetween.cpp)
nrmf_experiment(generate_experiment generate.cpp)
nrmf_experiment(fit2d_experiment fit2d.cpp)
