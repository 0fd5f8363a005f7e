find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per top-level folder under test, mirroring the source tree.
function(chromasweep_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main chromasweep_warnings)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE
    CHROMASWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CHROMASWEEP_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

chromasweep_test(test_colour
  SOURCES
    stages/colour/test_space.cpp
    stages/colour/test_reference.cpp
    stages/colour/test_fastmath.cpp
    stages/colour/test_opencv.cpp
    stages/colour/test_kernel.cpp
    stages/colour/test_cube.cpp
    stages/colour/test_exact_bins.cpp
    stages/colour/test_beyond.cpp
    stages/test_vector_math.cpp
    stages/test_convert.cpp
    stages/test_image_codec.cpp
    stages/test_conventions.cpp
    stages/test_backproject.cpp
    stages/test_learned.cpp
    stages/test_silhouette.cpp
    stages/test_gaussian_mixture.cpp
    stages/test_cluster.cpp
    stages/test_photo.cpp
    stages/test_classes.cpp
    stages/test_clipping.cpp
    stages/test_stats.cpp
  LIBS chromasweep_stages TBB::tbb PkgConfig::ZSTD)  # TBB: the whole-cube walks of test_exact_bins.cpp; zstd: forged images
# Its reference sums are each product rounded, then added, as the bootstrap's are.
set_source_files_properties(stages/test_stats.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

chromasweep_test(test_render SOURCES stages/render/test_renderer.cpp stages/search/test_office.cpp stages/search/test_search.cpp LIBS chromasweep_stages TBB::tbb)
chromasweep_test(test_annotations SOURCES stages/annotations/test_annotations.cpp LIBS chromasweep_annotations)
# LabelMe shapes against Pillow itself (labelme draws with it): a thin rasteriser for the script.
add_executable(annotations_rasterise stages/annotations/rasterise_main.cpp)
target_link_libraries(annotations_rasterise PRIVATE chromasweep_annotations chromasweep_warnings)
add_test(NAME optional.pil_labelme COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/check_labelme_pil.py" "$<TARGET_FILE:annotations_rasterise>")
set_tests_properties(optional.pil_labelme PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

chromasweep_test(test_db SOURCES db/test_sqlite.cpp db/test_store.cpp db/test_result_tables.cpp db/test_result_storage.cpp db/test_staging.cpp db/test_packed_rows.cpp LIBS chromasweep_db)

# The engine, with toy stages; and the real command line with them, for the
# process-level tests.
add_library(chromasweep_toy_stages STATIC pipeline/toy_stages.cpp)
target_link_libraries(chromasweep_toy_stages PUBLIC chromasweep_pipeline PRIVATE chromasweep_warnings)
add_executable(chromasweep_toy pipeline/toy_cli.cpp)
target_link_libraries(chromasweep_toy PRIVATE chromasweep_cli chromasweep_toy_stages chromasweep_warnings)
chromasweep_test(test_pipeline
  SOURCES pipeline/test_manifest.cpp pipeline/test_plan.cpp pipeline/test_executor.cpp pipeline/test_declare.cpp pipeline/test_shard.cpp
  LIBS chromasweep_toy_stages)
chromasweep_test(test_processes SOURCES pipeline/test_processes.cpp LIBS chromasweep_db)
add_dependencies(test_processes chromasweep_toy)

chromasweep_test(test_cli SOURCES cli/test_colour_command.cpp cli/test_scene_json.cpp cli/test_report_svg.cpp LIBS chromasweep_cli)

# The real binary: exit codes and messages as a user sees them.
add_test(NAME cli.colour_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/colour_binary.sh" "$<TARGET_FILE:chromasweep>")

# Optional cross-checks against software nobody here wrote (make deps-optional
# installs it): skipped (exit 77), not failed, where it is not installed.
function(chromasweep_optional_check name script)
  add_test(NAME optional.${name}
    COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/${script}" "$<TARGET_FILE:chromasweep>")
  set_tests_properties(optional.${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endfunction()
chromasweep_optional_check(skimage_colour check_skimage.py)                   # scikit-image's conversions
chromasweep_optional_check(povray_render check_povray.py)                     # the renderer against POV-Ray
chromasweep_optional_check(sklearn_average_precision check_sklearn_ap.py)     # counts and AP against numpy, scikit-learn
chromasweep_optional_check(sklearn_silhouette check_sklearn_silhouette.py)    # the silhouette against scikit-learn
chromasweep_optional_check(sklearn_cluster check_sklearn_cluster.py)          # EM, silhouettes, ARI, NMI against scikit-learn
chromasweep_optional_check(chromium_report check_report_browser.py)           # the HTML report opened in headless Chromium
chromasweep_optional_check(scipy_stats check_stats_scipy.py)                   # Wilcoxon, Holm, bootstrap against SciPy and statsmodels
# The colour spaces against colorjs.io and culori (npm, run with node; make deps-optional installs them into build/npm).
add_test(NAME optional.colorjs_culori
  COMMAND /usr/bin/python3 "${PROJECT_SOURCE_DIR}/scripts/check_colorjs.py" "$<TARGET_FILE:chromasweep>" "${CMAKE_BINARY_DIR}/npm")
set_tests_properties(optional.colorjs_culori PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

# The committed manifest schema is what the stages say it is.
add_test(NAME experiments.schema_is_current
  COMMAND bash -c "diff <($<TARGET_FILE:chromasweep> stages --schema) ${PROJECT_SOURCE_DIR}/experiments/manifest.schema.json && echo schema current")
# Every manifest in experiments/ is valid and plans.
add_test(NAME experiments.manifests_plan
  COMMAND bash -c "set -e; for m in ${PROJECT_SOURCE_DIR}/experiments/*.json; do case $m in *.schema.json) continue;; esac; $<TARGET_FILE:chromasweep> plan $m --db /nonexistent/plan-only.sqlite | tail -1; done")
add_test(NAME cli.render_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/render_binary.sh" "$<TARGET_FILE:chromasweep>" "${PROJECT_SOURCE_DIR}")
add_test(NAME cli.silhouette_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/silhouette_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.cluster_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/cluster_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.office_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/office_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.photo_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/photo_binary.sh" "$<TARGET_FILE:chromasweep>" "${PROJECT_SOURCE_DIR}")
add_test(NAME cli.recommend_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/recommend_binary.sh" "$<TARGET_FILE:chromasweep>" "${PROJECT_SOURCE_DIR}")
add_test(NAME cli.beyond_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/beyond_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.layout_bytes
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/layout_bytes.sh" "$<TARGET_FILE:chromasweep>" "${PROJECT_SOURCE_DIR}")
add_test(NAME cli.detect_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/detect_binary.sh" "$<TARGET_FILE:chromasweep>")
# The paper's synthetic manifest expands to exactly the study's 4752 renders.
add_test(NAME experiments.paper_synthetic_plans_4752_renders
  COMMAND bash -c "$<TARGET_FILE:chromasweep> plan ${PROJECT_SOURCE_DIR}/experiments/paper-synthetic.json --db /nonexistent/x.sqlite | grep -E '^render +render +4752 '")
add_test(NAME cli.report_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/report_binary.sh" "$<TARGET_FILE:chromasweep>")
# The shipped manifests plan when named relative to the working directory, as the docs run them.
add_test(NAME experiments.manifests_plan_from_the_repository
  COMMAND bash -c "set -e; for m in experiments/paper-real.json experiments/quick.json; do $<TARGET_FILE:chromasweep> plan $m --db /nonexistent/plan-only.sqlite | tail -1; done"
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")

# The stage declarations against a database of the previous version, and the
# reports against the views (both on copies of tests/fixtures/previous-version.sqlite).
chromasweep_test(test_registry SOURCES registry/test_fixture.cpp report/test_reports_read_views.cpp report/test_confidence.cpp report/test_shared_reads.cpp LIBS chromasweep_registry)
add_test(NAME cli.stage_options_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/stage_options_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.conventions_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/conventions_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.claims_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/claims_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.migrate_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/migrate_binary.sh" "$<TARGET_FILE:chromasweep>" "${CMAKE_CURRENT_SOURCE_DIR}/fixtures/previous-version.sqlite")
# docs/adding-a-stage.md quotes its files verbatim, and its worked example prints what it shows.
add_test(NAME cli.adding_a_stage_doc
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/adding_a_stage_doc.sh" "$<TARGET_FILE:chromasweep>" "${PROJECT_SOURCE_DIR}")
# The views are the same however the database was written: one worker, two, or killed and resumed.
add_test(NAME cli.stats_binary
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/stats_binary.sh" "$<TARGET_FILE:chromasweep>")
add_test(NAME cli.deterministic_views
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/deterministic_views.sh" "$<TARGET_FILE:chromasweep>")
# Hostile and careless input to the command line: handled, named, bounded.
add_test(NAME cli.hostile_input
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_input.sh" "$<TARGET_FILE:chromasweep>" "$<TARGET_FILE:chromasweep_toy>")

# Fuzz targets (tests/fuzz; `make fuzz` builds them with clang's libFuzzer
# and runs each for a bounded time). Here, with the normal compiler, their
# replay over the regression inputs: every crash a fuzzer found stays fixed.
foreach(target manifest artifacts)
  add_executable(fuzz_${target}_replay fuzz/fuzz_${target}.cpp fuzz/replay.cpp)
  target_link_libraries(fuzz_${target}_replay PRIVATE chromasweep_registry chromasweep_warnings)
  add_test(NAME fuzz.${target}_regressions COMMAND fuzz_${target}_replay "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${target}")
  if(CHROMASWEEP_FUZZ)
    add_executable(fuzz_${target} fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE chromasweep_registry)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# The cluster backend against a real single-node Slurm (scripts/slurm-local.sh
# starts it; make deps-optional installs it); skipped (77) without it.
add_test(NAME cli.slurm_cluster
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cli/slurm_cluster.sh" "$<TARGET_FILE:chromasweep>" "$<TARGET_FILE:chromasweep_toy>" "${PROJECT_SOURCE_DIR}")
set_tests_properties(cli.slurm_cluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
