# The annotation formats (COCO, LabelMe, Pascal VOC) read into label masks,
# and their writers. A boundary library: it reads files and JSON, which the
# stages themselves never do.
find_package(PNG REQUIRED)
add_library(chromasweep_annotations STATIC
  rle.cpp
  coco.cpp
  pillow_draw.cpp
  labelme.cpp
  voc.cpp
  classes_file.cpp
  writers.cpp
  detail.cpp
  annotated_photo.cpp)
target_include_directories(chromasweep_annotations PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(chromasweep_annotations
  PUBLIC chromasweep_stages nlohmann_json::nlohmann_json
  PRIVATE PNG::PNG chromasweep_warnings)
# The references' arithmetic exactly: Pillow's float crossings and maskApi's
# doubles, each operation rounded on its own (no fused multiply-add).
set_source_files_properties(rle.cpp pillow_draw.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
