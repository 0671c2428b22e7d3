# Computing code: SO(3), skeleton and forward kinematics, MLP, projection, Vulkan (DESIGN §5).
set(NRMF_SHADERS dense_forward dense_backward encoder_forward encoder_backward affine projection_status pose_step motion_step)
set(spv_dir ${CMAKE_BINARY_DIR}/shaders)
file(MAKE_DIRECTORY ${spv_dir})
set(spv_files "")
foreach(s ${NRMF_SHADERS})
  # --depfile makes a change to an included file (shaders/common.glsl) rebuild the shader.
  add_custom_command(
    OUTPUT ${spv_dir}/${s}.spv
    COMMAND Vulkan::glslangValidator -V --target-env vulkan1.1 -I${CMAKE_SOURCE_DIR}/shaders
            ${CMAKE_SOURCE_DIR}/shaders/${s}.comp -o ${spv_dir}/${s}.spv --depfile ${spv_dir}/${s}.spv.d
    DEPENDS ${CMAKE_SOURCE_DIR}/shaders/${s}.comp
    DEPFILE ${spv_dir}/${s}.spv.d
    COMMENT "glslang: shaders/${s}.comp"
    VERBATIM)
  list(APPEND spv_files ${spv_dir}/${s}.spv)
endforeach()
add_custom_command(
  OUTPUT ${spv_dir}/embedded_shaders.cpp
  COMMAND ${CMAKE_COMMAND} -DDIR=${spv_dir} "-DNAMES=${NRMF_SHADERS}" -DOUT=${spv_dir}/embedded_shaders.cpp
          -P ${CMAKE_SOURCE_DIR}/shaders/embed.cmake
  DEPENDS ${spv_files} ${CMAKE_SOURCE_DIR}/shaders/embed.cmake
  COMMENT "Embedding SPIR-V"
  VERBATIM)

add_library(nrmf_kernels STATIC
  skeleton/skeleton.cpp
  skeleton/forward_kinematics.cpp
  mlp/field_net.cpp
  mlp/evaluator_reference.cpp
  mlp/evaluator_eigen.cpp
  mlp/evaluator_dispatch.cpp
  projection/rmf_grad.cpp
  projection/rmf_integrator.cpp
  projection/fibre.cpp
  projection/fibre_projection.cpp
  projection/fibre_prior_fit.cpp
  projection/metric_projection.cpp
  priors/rotation_prior.cpp
  priors/window_prior.cpp
  priors/window_prior_evaluator.cpp
  priors/trajectory_field.cpp
  priors/window_denoiser.cpp
  parallel/thread_budget.cpp
  parallel/cluster.cpp
  parallel/ordered_sum.cpp
  vulkan/context.cpp
  vulkan/compute.cpp
  vulkan/device_layout.cpp
  vulkan/recorder.cpp
  vulkan/mirror.cpp
  vulkan/evaluator_vulkan.cpp
  ${spv_dir}/embedded_shaders.cpp
)
target_include_directories(nrmf_kernels PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(nrmf_kernels PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX Vulkan::Vulkan)
if(MPI_CXX_FOUND)
  target_link_libraries(nrmf_kernels PUBLIC MPI::MPI_CXX)
  target_compile_definitions(nrmf_kernels PRIVATE NRMF_HAVE_MPI)
endif()

# The register-tiled kernel once per instruction set, chosen at run time (mlp/evaluator_dispatch.cpp).
# Its own code has internal linkage; the std:: inline functions it instantiates are shared COMDAT
# copies, and the linker keeps the first one it loads: the generic variant comes first (and every
# other translation unit is generic too), so no AVX instruction leaks into code a plain CPU runs.
if(NRMF_NATIVE)
  set(NRMF_TILED_ISAS native)
  target_compile_definitions(nrmf_kernels PRIVATE NRMF_TILED_NATIVE)
else()
  set(NRMF_TILED_ISAS generic avx2 avx512)
endif()
# -Wno-psabi: the 64-byte vectors of the narrower variants pass between functions with internal
# linkage only, so the ABI note GCC gives for them concerns no call across translation units.
set(tiled_flags_native -Wno-psabi)
set(tiled_flags_generic -Wno-psabi)
set(tiled_flags_avx2 -march=x86-64-v3 -Wno-psabi)
set(tiled_flags_avx512 -march=x86-64-v4)
foreach(isa ${NRMF_TILED_ISAS})
  add_library(nrmf_tiled_${isa} OBJECT mlp/evaluator_tiled.cpp)
  target_compile_definitions(nrmf_tiled_${isa} PRIVATE NRMF_ISA=${isa})
  target_compile_options(nrmf_tiled_${isa} PRIVATE ${tiled_flags_${isa}})
  target_include_directories(nrmf_tiled_${isa} PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(nrmf_tiled_${isa} PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX)
  target_sources(nrmf_kernels PRIVATE $<TARGET_OBJECTS:nrmf_tiled_${isa}>)
endforeach()
