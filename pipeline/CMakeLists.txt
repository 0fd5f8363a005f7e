# pipeline/: the engine (manifests, plans, keys, the scheduler, the typed
# stage declarations of declare.hpp), which knows nothing of colour.
add_library(chromasweep_pipeline STATIC
  key.cpp
  stage.cpp
  manifest.cpp
  plan.cpp
  progress.cpp
  executor.cpp
  scaleout/shard.cpp
  scaleout/run_folder.cpp
  scaleout/process.cpp
  scaleout/slurm.cpp)
target_include_directories(chromasweep_pipeline PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(chromasweep_pipeline
  PUBLIC chromasweep_db nlohmann_json::nlohmann_json TBB::tbb
  PRIVATE xxhash chromasweep_warnings)

# pipeline/report: the text report and the HTML page, a section a file,
# every number from the measures of measures.cpp, read from the views.
add_library(chromasweep_report STATIC
  report/common.cpp
  report/measures.cpp
  report/shared_reads.cpp
  report/confidence.cpp
  report/page.cpp
  report/svg.cpp
  report/sample_maps.cpp
  report/detectability.cpp
  report/discriminability.cpp
  report/search.cpp
  report/summary.cpp
  report/text_report.cpp
  report/claims.cpp
  report/html_report.cpp)
# The study's claims, built in (report/claims.hpp); a change to the file reconfigures.
file(READ "${PROJECT_SOURCE_DIR}/experiments/claims/study-claims.json" CHROMASWEEP_STUDY_CLAIMS)
configure_file(report/claims_data.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/generated/pipeline/report/claims_data.hpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/experiments/claims/study-claims.json")
target_include_directories(chromasweep_report PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(chromasweep_report
  PUBLIC chromasweep_db chromasweep_stages nlohmann_json::nlohmann_json TBB::tbb
  PRIVATE chromasweep_warnings)
target_compile_definitions(chromasweep_report PRIVATE CHROMASWEEP_VERSION="${PROJECT_VERSION}")

# pipeline/registry: where the engine meets colour. Every stage declared in
# a file of its own, registered in registry.cpp.
add_library(chromasweep_registry STATIC
  registry/types.cpp
  registry/catalogue.cpp
  registry/registry.cpp
  registry/render.cpp
  registry/swatches.cpp
  registry/photo.cpp
  registry/chart_patches.cpp
  registry/chart_reference.cpp
  registry/normalise.cpp
  registry/convert.cpp
  registry/template.cpp
  registry/learn.cpp
  registry/backproject.cpp
  registry/cluster.cpp
  registry/search.cpp
  registry/clipping.cpp)
target_link_libraries(chromasweep_registry
  PUBLIC chromasweep_pipeline chromasweep_report chromasweep_stages chromasweep_annotations
  PRIVATE chromasweep_warnings)

# pipeline/cli: the commands, a library so tests can drive them in-process,
# and the thin executable build/chromasweep.
add_library(chromasweep_cli STATIC
  cli/commands.cpp
  cli/stage_options.cpp
  cli/image_files.cpp
  cli/colour_command.cpp
  cli/table_output.cpp
  cli/export_command.cpp
  cli/silhouette_command.cpp
  cli/stats_command.cpp
  cli/cluster_command.cpp
  cli/csv_points.cpp
  cli/office_command.cpp
  cli/stages_command.cpp
  cli/scene_json.cpp
  cli/scaleout_command.cpp
  cli/recommend_command.cpp
  cli/annotations_command.cpp)
target_link_libraries(chromasweep_cli
  PUBLIC chromasweep_registry CLI11::CLI11
  PRIVATE chromasweep_warnings)
target_compile_definitions(chromasweep_cli PUBLIC CHROMASWEEP_VERSION="${PROJECT_VERSION}")

add_executable(chromasweep cli/main.cpp)
target_link_libraries(chromasweep PRIVATE chromasweep_cli chromasweep_warnings)
