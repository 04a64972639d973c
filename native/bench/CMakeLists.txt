find_package(benchmark REQUIRED)
add_executable(mien_bench bench_engine.cpp)
target_link_libraries(mien_bench PRIVATE mien_engine benchmark::benchmark)
# The edits around a drag, through the C ABI only: the same source builds against any version
# of the library, for before/after series.
add_executable(mien_edit_bench bench_edits.cpp)
target_link_libraries(mien_edit_bench PRIVATE mien benchmark::benchmark)
