# Development micro-benchmark of the runtime's forms and kernel paths (no peers; bench/runtime
# compares against them).
add_executable(speed_bench speed_bench.cc)
target_link_libraries(speed_bench PRIVATE trajcast_fold trajcast_formats trajcast_runtime)
trajcast_set_warnings(speed_bench)
