# stages/: the pure functions of the pipeline. No TBB, SQLite or JSON here
# (stages/annotations/, the boundary that reads annotation files, parses JSON;
# the one TBB arena is the renderer's, which keeps Embree's own TBB build of a
# scene on one thread: render/renderer.cpp).

# The colour formulas on their own, so the range generator can be built
# before the constants it writes exist.
add_library(chromasweep_colour_formulas OBJECT
  colour/space.cpp
  colour/reference.cpp
  colour/cube_walk.cpp)
target_include_directories(chromasweep_colour_formulas PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(chromasweep_colour_formulas PRIVATE chromasweep_warnings)

add_executable(gen_cube_ranges colour/gen_cube_ranges.cpp)
target_link_libraries(gen_cube_ranges PRIVATE chromasweep_colour_formulas chromasweep_warnings)
add_custom_target(regen-ranges
  COMMAND gen_cube_ranges "${CMAKE_CURRENT_SOURCE_DIR}/colour/cube_ranges.inc"
  COMMENT "Recomputing stages/colour/cube_ranges.inc over the whole 8-bit cube")

add_library(chromasweep_stages STATIC
  image.cpp
  swatches.cpp
  convert.cpp
  distinct.cpp
  templates.cpp
  learned.cpp
  backproject.cpp
  silhouette.cpp
  gaussian_mixture.cpp
  agreement.cpp
  cluster.cpp
  photo.cpp
  classes.cpp
  clipping.cpp
  stats/bootstrap.cpp
  stats/rank_tests.cpp
  search/office.cpp
  search/search.cpp
  render/renderer.cpp
  render/study_scene.cpp
  render/study_render.cpp
  colour/quantise.cpp
  colour/ranges.cpp
  colour/kernel.cpp
  colour/detail/kernel_baseline.cpp
  colour/detail/kernel_avx2.cpp)
target_link_libraries(chromasweep_stages
  PUBLIC chromasweep_colour_formulas OpenCV::core OpenCV::imgproc OpenCV::imgcodecs
  PRIVATE embree TBB::tbb PkgConfig::ZSTD chromasweep_warnings)
# The kernel is compiled twice, chosen at run time (kernel.cpp): no -march=native.
# -fno-trapping-math lets GCC turn the formulas' selects into blends (it will
# not otherwise speculate a division); it changes no result, only the promise
# about floating-point exception flags, which nothing here reads.
# The silhouette's pair loop: OpenMP simd (no OpenMP runtime) lets GCC vectorise its
# sums without -ffast-math; -fno-math-errno lets sqrt vectorise (no errno branch).
set_source_files_properties(silhouette.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd;-fno-math-errno")
# EM's E- and M-steps are loops over points: the same flags let them vectorise
# (the exponential is the file's own polynomial, not a library call), and
# -fno-trapping-math lets its clamp and the argmax selects become blends.
set_source_files_properties(gaussian_mixture.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd;-fno-math-errno;-fno-trapping-math")
set_source_files_properties(colour/detail/kernel_baseline.cpp
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math;-fno-math-errno")
set_source_files_properties(colour/detail/kernel_avx2.cpp
  PROPERTIES COMPILE_OPTIONS "-O3;-mavx2;-mfma;-ffp-contract=fast;-fno-trapping-math;-fno-math-errno")
# The resampled sums are compiled for AVX-512, AVX2 and the baseline (target
# clones): no fused multiply-add in any of them, so a sum is the same bits on
# every machine (docs/confidence.md).
set_source_files_properties(stats/bootstrap.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
# The renderer's shading runs over a packet's 16 lanes in target clones too:
# no multiply-add fused, so every clone makes the scalar formulas' bits (the
# pinned renders); -fno-math-errno and -fno-trapping-math let sqrt, division
# and the selects vectorise; -fopenmp-simd (no OpenMP runtime) the shadow
# rays' bounds' min/max over a packet.
set_source_files_properties(render/renderer.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fopenmp-simd;-ffp-contract=off;-fno-math-errno;-fno-trapping-math")
add_subdirectory(annotations)
