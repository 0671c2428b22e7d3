# Host code: I/O, import, motion states, data set, CLI (DESIGN §5).
# The viewer page's script is a file of its own, embedded at build time as the shaders are.
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer_script.cpp
  COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/report/viewer.js -DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_script.cpp
          -DNAME=kViewerScript -P ${CMAKE_CURRENT_SOURCE_DIR}/report/embed_text.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/report/viewer.js ${CMAKE_CURRENT_SOURCE_DIR}/report/embed_text.cmake)
add_library(nrmf_host STATIC
  io/text_file.cpp
  io/bvh.cpp
  io/npy.cpp
  io/hdf5_file.cpp
  io/camera.cpp
  io/npz.cpp
  io/json_text.cpp
  io/scene_sdf.cpp
  import/amass.cpp
  import/source_profile.cpp
  import/retarget.cpp
  import/clean.cpp
  import/resample.cpp
  import/import.cpp
  import/rig_out.cpp
  import/smpl_model.cpp
  motion/motion.cpp
  motion/motion_formats.cpp
  motion/input_frame.cpp
  motion/states.cpp
  motion/synthetic.cpp
  motion/motion_noise.cpp
  motion/keypoint_formats.cpp
  tto/variables.cpp
  tto/position_terms.cpp
  tto/prior_energies.cpp
  tto/prior.cpp
  tto/field_priors.cpp
  tto/trajectory_prior.cpp
  tto/score_prior.cpp
  tto/langevin.cpp
  tto/classical_priors.cpp
  tto/initialise.cpp
  tto/denoise.cpp
  tto/inbetween.cpp
  tto/library_fill.cpp
  tto/fit2d.cpp
  tto/generate.cpp
  tto/grounding.cpp
  tto/smoothing.cpp
  tto/priors.cpp
  tto/stage_report.cpp
  tto/task_report.cpp
  tto/scene.cpp
  tto/body_scale.cpp
  benchmark/amass_clips.cpp
  benchmark/denoise_benchmark.cpp
  benchmark/benchmark_output.cpp
  benchmark/lafan1_protocol.cpp
  benchmark/inbetween_benchmark.cpp
  benchmark/threedpw.cpp
  benchmark/fit2d_benchmark.cpp
  dataset/dataset.cpp
  training/knn.cpp
  training/targets.cpp
  training/trainer.cpp
  training/trajectory_training.cpp
  training/score_matching.cpp
  training/window_denoiser_training.cpp
  model/model.cpp
  priors/rotation_prior.cpp
  priors/window_prior.cpp
  priors/motion_library.cpp
  training/train_model.cpp
  training/task_states.cpp
  model/scoring.cpp
  model/backend.cpp
  model/backend_bench.cpp
  report/plots.cpp
  report/viewer.cpp
  report/demo_page.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_script.cpp
)
target_include_directories(nrmf_host PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nrmf_host PUBLIC nrmf_kernels HDF5::HDF5 nlohmann_json::nlohmann_json PRIVATE faiss ZLIB::ZLIB PkgConfig::LIBZIP)
target_compile_definitions(nrmf_host PRIVATE NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" NRMF_VERSION="${PROJECT_VERSION}")

add_executable(nrmf
  cli/main.cpp
  cli/commands_io.cpp
  cli/commands_info.cpp
  cli/commands_check.cpp
  cli/commands_fields.cpp
  cli/commands_tasks.cpp
  cli/commands_view.cpp
  cli/commands_bench.cpp
  cli/commands_benchmark.cpp
  cli/task_io.cpp
  cli/demo.cpp
  cli/batch.cpp
  cli/progress.cpp
)
target_link_libraries(nrmf PRIVATE nrmf_host CLI11::CLI11)
# CLI11 and nlohmann-json are header-only and dominate the command files' compile time.
target_precompile_headers(nrmf PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Core>)
target_compile_definitions(nrmf PRIVATE NRMF_VERSION="${PROJECT_VERSION}" NRMF_DEFAULT_DATA="${NRMF_DEFAULT_DATA}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(nrmf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(NRMF_SANITIZE)
  # The command layer is option parsing and JSON around the library calls the sanitizers are
  # after; unoptimised, its template-heavy files compile much faster and still run instrumented.
  target_compile_options(nrmf PRIVATE -O0)
endif()
