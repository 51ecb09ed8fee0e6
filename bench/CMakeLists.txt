add_executable(linear_bench linear_bench.cpp fma_peak.cpp ${PROJECT_SOURCE_DIR}/cli/device_json.cpp)
target_include_directories(linear_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(linear_bench PRIVATE toho toho_kernels Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
target_compile_options(linear_bench PRIVATE ${TOHO_WARNINGS} ${TOHO_ARCH_FLAGS} -Wno-maybe-uninitialized)

add_executable(inbetween_bench inbetween_bench.cpp)
target_include_directories(inbetween_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(inbetween_bench PRIVATE toho nlohmann_json::nlohmann_json)
target_compile_options(inbetween_bench PRIVATE ${TOHO_WARNINGS})

add_executable(body_bench body_bench.cpp)
target_include_directories(body_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(body_bench PRIVATE toho nlohmann_json::nlohmann_json)
target_compile_options(body_bench PRIVATE ${TOHO_WARNINGS})

add_executable(generator_bench generator_bench.cpp)
target_include_directories(generator_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(generator_bench PRIVATE toho nlohmann_json::nlohmann_json)
target_compile_options(generator_bench PRIVATE ${TOHO_WARNINGS})

add_executable(upsample_bench upsample_bench.cpp)
target_include_directories(upsample_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(upsample_bench PRIVATE toho nlohmann_json::nlohmann_json)
target_compile_options(upsample_bench PRIVATE ${TOHO_WARNINGS})

add_executable(pipeline_compile_bench pipeline_compile_bench.cpp)
target_include_directories(pipeline_compile_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(pipeline_compile_bench PRIVATE toho toho_kernels nlohmann_json::nlohmann_json)
target_compile_options(pipeline_compile_bench PRIVATE ${TOHO_WARNINGS})
