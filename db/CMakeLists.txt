# db/: the only code that talks to SQLite.
add_library(chromasweep_db STATIC sqlite.cpp store.cpp result_storage.cpp lock.cpp merge.cpp staging.cpp packed_rows.cpp)
target_include_directories(chromasweep_db PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(chromasweep_db PUBLIC SQLite::SQLite3 PRIVATE xxhash chromasweep_warnings)
