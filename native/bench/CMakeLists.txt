find_package(benchmark REQUIRED)
add_executable(mien_bench bench_engine.cpp)
target_link_libraries(mien_bench PRIVATE mien_engine benchmark::benchmark)
# The brute-force insertion region the engine's is measured against lives with the tests.
target_include_directories(mien_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../tests)
