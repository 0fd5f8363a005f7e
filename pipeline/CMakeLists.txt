# pipeline/: the engine (manifests, plans, keys, the scheduler), which knows
# nothing of colour.
add_library(chromasweep_pipeline STATIC
  key.cpp
  stage.cpp
  manifest.cpp
  plan.cpp
  progress.cpp
  executor.cpp)
target_include_directories(chromasweep_pipeline PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(chromasweep_pipeline
  PUBLIC chromasweep_db nlohmann_json::nlohmann_json TBB::tbb
  PRIVATE xxhash chromasweep_warnings)

# pipeline/cli: the application: the stage recipe and the commands, a library
# so tests can drive them in-process, and the thin executable build/chromasweep.
add_library(chromasweep_cli STATIC
  cli/colour_command.cpp
  cli/stage_table.cpp
  cli/commands.cpp
  cli/report_command.cpp
  cli/table_output.cpp
  cli/export_command.cpp
  report/svg.cpp
  report/html_report.cpp
  report/sample_maps.cpp
  cli/silhouette_command.cpp
  cli/cluster_command.cpp
  cli/csv_points.cpp
  cli/office_command.cpp
  cli/stages_command.cpp
  cli/scene_json.cpp)
target_link_libraries(chromasweep_cli
  PUBLIC chromasweep_pipeline chromasweep_stages CLI11::CLI11
  PRIVATE chromasweep_warnings)
target_compile_definitions(chromasweep_cli PUBLIC CHROMASWEEP_VERSION="${PROJECT_VERSION}")

add_executable(chromasweep cli/main.cpp)
target_link_libraries(chromasweep PRIVATE chromasweep_cli chromasweep_warnings)
