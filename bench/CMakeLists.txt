find_package(benchmark REQUIRED)

# One workload per folder, one file per variant (ours, the OpenCV reference).
add_executable(bench_colour_convert
  colour_convert/common.cpp
  colour_convert/chromasweep.cpp
  colour_convert/opencv.cpp)
target_link_libraries(bench_colour_convert PRIVATE chromasweep_stages benchmark::benchmark
  benchmark::benchmark_main chromasweep_warnings)

add_executable(bench_render render/bench_render.cpp)
target_link_libraries(bench_render PRIVATE chromasweep_stages nlohmann_json::nlohmann_json chromasweep_warnings)

add_executable(bench_detectability detectability/bench_detectability.cpp)
target_link_libraries(bench_detectability PRIVATE chromasweep_stages nlohmann_json::nlohmann_json chromasweep_warnings)

add_executable(bench_silhouette silhouette/bench_silhouette.cpp)
target_link_libraries(bench_silhouette PRIVATE chromasweep_stages nlohmann_json::nlohmann_json chromasweep_warnings)

add_executable(bench_cluster cluster/bench_cluster.cpp)
target_link_libraries(bench_cluster PRIVATE chromasweep_stages nlohmann_json::nlohmann_json chromasweep_warnings)

add_executable(bench_search search/bench_search.cpp)
target_link_libraries(bench_search PRIVATE chromasweep_stages nlohmann_json::nlohmann_json chromasweep_warnings)
