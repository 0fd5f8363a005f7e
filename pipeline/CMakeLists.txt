# pipeline/cli: the command-line front end, a library so tests can drive the
# commands in-process, and the thin executable build/chromasweep.
add_library(chromasweep_cli STATIC
  cli/colour_command.cpp)
target_include_directories(chromasweep_cli PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(chromasweep_cli PUBLIC chromasweep_stages chromasweep_db PRIVATE chromasweep_warnings)
target_compile_definitions(chromasweep_cli PUBLIC CHROMASWEEP_VERSION="${PROJECT_VERSION}")

add_executable(chromasweep cli/main.cpp)
target_link_libraries(chromasweep PRIVATE chromasweep_cli CLI11::CLI11 chromasweep_warnings)
