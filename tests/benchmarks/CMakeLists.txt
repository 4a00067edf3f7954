# Google Benchmark programs; not part of ctest. Build with -DDNFKIT_NATIVE=ON
# for tuned figures, run ./build/tests/benchmarks/dnfkit_bench_dsp.
find_package(benchmark REQUIRED)
add_executable(dnfkit_bench_dsp bench_dsp.cpp ../support/reference.cpp)
target_include_directories(dnfkit_bench_dsp PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(dnfkit_bench_dsp PRIVATE
  DNFKIT_REFERENCE_DIR="${DNFKIT_REFERENCE_DIR}"
  DNFKIT_SHARED_DATASETS="${DNFKIT_SHARED_DATASETS}")
target_link_libraries(dnfkit_bench_dsp PRIVATE dnfkit::dsp dnfkit::io benchmark::benchmark nlohmann_json::nlohmann_json
                                               dnfkit_build_flags)

add_executable(dnfkit_bench_dnf bench_dnf.cpp)
target_link_libraries(dnfkit_bench_dnf PRIVATE dnfkit::dnf benchmark::benchmark dnfkit_build_flags)

add_executable(dnfkit_bench_learners bench_learners.cpp)
target_link_libraries(dnfkit_bench_learners PRIVATE dnfkit::closed_loop benchmark::benchmark dnfkit_build_flags)

add_executable(dnfkit_bench_pipeline bench_pipeline.cpp)
target_link_libraries(dnfkit_bench_pipeline PRIVATE dnfkit::pipeline dnfkit::datasets benchmark::benchmark
                                                    dnfkit_build_flags)
