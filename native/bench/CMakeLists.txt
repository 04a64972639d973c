find_package(benchmark REQUIRED)
add_executable(mien_bench bench_engine.cpp)
target_link_libraries(mien_bench PRIVATE mien_engine benchmark::benchmark)
# The brute-force insertion region the engine's is measured against lives with the tests.
target_include_directories(mien_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../tests)
# The edits around a drag, through the C ABI only: the same source builds against any version
# of the library, for before/after series.
add_executable(mien_edit_bench bench_edits.cpp)
target_link_libraries(mien_edit_bench PRIVATE mien benchmark::benchmark)
