# One GoogleTest executable per module folder (DESIGN §5), labelled by backend (cpu, vulkan) and,
# for the end-to-end runs that take seconds each, slow (ctest -LE slow skips them).
include(GoogleTest)

# Registers a test executable's tests: those matching `vulkan_filter` under the vulkan label,
# the rest as `label`.
function(nrmf_discover target label vulkan_filter)
  if(vulkan_filter)
    gtest_discover_tests(${target} TEST_FILTER "${vulkan_filter}" PROPERTIES LABELS vulkan DISCOVERY_TIMEOUT 60)
    gtest_discover_tests(${target} TEST_FILTER "-${vulkan_filter}" PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_executable(test_kernels
  kernels/test_so3.cpp
  kernels/test_skeleton.cpp
  kernels/test_mlp.cpp
  kernels/test_parity.cpp
  kernels/test_trajectory_field.cpp
  kernels/test_vulkan_abi.cpp
  kernels/test_projection.cpp
  kernels/test_parallel.cpp
)
target_include_directories(test_kernels PRIVATE support)
target_link_libraries(test_kernels PRIVATE nrmf_kernels GTest::gtest_main)
target_compile_definitions(test_kernels PRIVATE NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(NRMF_NATIVE)
  target_compile_definitions(test_kernels PRIVATE NRMF_TILED_NATIVE)  # one tiled variant only
endif()
nrmf_discover(test_kernels cpu "*Vulkan*")

add_executable(test_host
  host/io/test_bvh.cpp
  host/io/test_npy.cpp
  host/io/test_scene_sdf.cpp
  host/import/test_import.cpp
  host/import/test_amass.cpp
  host/import/test_rig_out.cpp
  host/import/test_smpl_model.cpp
  host/benchmark/test_amass_benchmark.cpp
  host/benchmark/test_lafan1_benchmark.cpp
  host/benchmark/test_threedpw_benchmark.cpp
  host/motion/test_states.cpp
  host/motion/test_input_frame.cpp
  host/motion/test_keypoint_formats.cpp
  host/dataset/test_dataset.cpp
  host/training/test_training.cpp
  host/model/test_projection.cpp
  host/model/test_backend_bench.cpp
  host/tto/test_tto.cpp
  host/tto/test_body_scale.cpp
  host/cli/test_cli.cpp
  host/cli/test_robustness.cpp
  host/cli/test_rig_cli.cpp
  host/cli/test_user_edges.cpp
  host/report/test_report.cpp
)
target_include_directories(test_host PRIVATE support)
target_link_libraries(test_host PRIVATE nrmf_host GTest::gtest_main ZLIB::ZLIB)
target_compile_definitions(test_host PRIVATE
  NRMF_TEST_DATA="${NRMF_DEFAULT_DATA}"
  NRMF_BINARY="$<TARGET_FILE:nrmf>"
  NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(test_host nrmf)
nrmf_discover(test_host cpu "")

add_executable(test_vulkan vulkan/test_vulkan.cpp)
target_include_directories(test_vulkan PRIVATE support)
target_link_libraries(test_vulkan PRIVATE nrmf_host GTest::gtest_main)
target_compile_definitions(test_vulkan PRIVATE NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}" NRMF_BINARY="$<TARGET_FILE:nrmf>")
add_dependencies(test_vulkan nrmf)
nrmf_discover(test_vulkan vulkan "")

# The end-to-end runs that take 2.5-10 s each on two cores also carry the slow label (ctest -LE
# slow leaves them out). Set by a CTest include file that runs after the discovered tests are
# defined: gtest_discover_tests (CMake 3.25) flattens list-valued properties.
set(slow_cpu Cli.DemoWritesReport Cli.InbetweenFillsTheGapAndKeepsTheRest Cli.Fit2dImprovesAJitteryInitialisation
  Cli.DenoiseCleansNoisyJoints Interrupt.KilledTrainingResumesToTheSameModel Interrupt.KilledWritesLeaveTheOldOrTheCompleteFile
  Trainer.LearnsDeterministicallyAndResumesExactly Denoise.WindowsBlendWithoutSeams Mpi.BatchDenoiseOnTwoRanksEqualsOneProcess
  Cli.DenoiseStaysOutOfAScene Mpi.TrainingOnTwoRanksEqualsOneProcess Dataset.DisjointSplitOfTheSharedData)
set(slow_vulkan VulkanTest.LargeBatchGuardsTheLoopLimit VulkanTest.TasksRunOnTheDeviceLikeOnTheCpu)
set(slow_file ${CMAKE_CURRENT_BINARY_DIR}/slow_labels.cmake)
file(WRITE ${slow_file} "set_tests_properties(${slow_cpu} PROPERTIES LABELS \"cpu;slow\")\nset_tests_properties(${slow_vulkan} PROPERTIES LABELS \"vulkan;slow\")\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${slow_file})

# The README's example outputs are what the program prints (scripts/readme_examples.py --write).
add_test(NAME Readme.ExamplesMatchTheProgram COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/scripts/readme_examples.py --check)
set_tests_properties(Readme.ExamplesMatchTheProgram PROPERTIES LABELS "cpu;slow" SKIP_RETURN_CODE 77)

# The CI tree checks (include order, formatting) fail on a violation (tests/scripts/test_checks.sh).
add_test(NAME Checks.LayerAndFormatChecksCanFail COMMAND bash ${CMAKE_SOURCE_DIR}/tests/scripts/test_checks.sh)
set_tests_properties(Checks.LayerAndFormatChecksCanFail PROPERTIES LABELS cpu SKIP_RETURN_CODE 77)

if(NRMF_SANITIZE)
  # As for the command layer (host/CMakeLists.txt): the tests' own code is assertions around the
  # library, which keeps its -O1; gtest's macros compile much faster unoptimised.
  target_compile_options(test_kernels PRIVATE -O0)
  target_compile_options(test_host PRIVATE -O0)
else()
  # In the release build too the tests' own code needs no -O3 (the library keeps it), and gtest's
  # macros compile much faster at -O1.
  foreach(t test_kernels test_host test_vulkan)
    target_compile_options(${t} PRIVATE $<$<CONFIG:Release>:-O1>)
  endforeach()
endif()
