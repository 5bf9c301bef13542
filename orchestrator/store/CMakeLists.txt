# store: the SQLite Store (docs/database.md). Schema scripts are compiled in, so the
# executables never look for db/ at run time.
target_sources(rheo_core PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/store_open.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/job_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/job_insert.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/attempt_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/result_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/status_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sql_console.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sqlite.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/series_csv.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/series_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/series_reader.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/samples_vtab.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/format.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/analysis_rows.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/analysis_reads.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/placement_rows.cpp)
# The embedding custom commands only get build rules in the directory that defines them, so
# the embedded scripts are compiled by an object library of this directory and linked into
# rheo_core.
add_library(rheo_store_sql OBJECT)
rheo_embed_text(rheo_store_sql store_schema_v1 ${PROJECT_SOURCE_DIR}/db/schema.sql)
rheo_embed_text(rheo_store_sql store_migration_v2
                ${PROJECT_SOURCE_DIR}/db/migrations/002_attempt_worker.sql)
rheo_embed_text(rheo_store_sql store_migration_v3
                ${PROJECT_SOURCE_DIR}/db/migrations/003_estimators.sql)
rheo_embed_text(rheo_store_sql store_migration_v4 ${PROJECT_SOURCE_DIR}/db/migrations/004_fits.sql)
rheo_embed_text(rheo_store_sql store_migration_v5
                ${PROJECT_SOURCE_DIR}/db/migrations/005_placement.sql)
rheo_embed_text(rheo_store_sql store_migration_v6
                ${PROJECT_SOURCE_DIR}/db/migrations/006_isotropic.sql)
rheo_embed_text(rheo_store_sql store_migration_v7
                ${PROJECT_SOURCE_DIR}/db/migrations/007_counts.sql)
rheo_embed_text(rheo_store_sql store_migration_v8
                ${PROJECT_SOURCE_DIR}/db/migrations/008_series.sql)
rheo_embed_text(rheo_store_sql store_views ${PROJECT_SOURCE_DIR}/db/views.sql)
target_sources(rheo_core PRIVATE $<TARGET_OBJECTS:rheo_store_sql>)
# Hardening (issue 8): safe output files, result validation, read-only opening.
target_sources(rheo_core PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/output_file.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/read_only_open.cpp)
# The `samples` virtual table for other SQLite clients (sqlite3's .load, Python's
# load_extension): build/lib/rheosweep_series.so, installed to lib/rheosweep/.
add_library(rheosweep_series MODULE
  ${CMAKE_CURRENT_SOURCE_DIR}/series_extension.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/series_reader.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/samples_vtab.cpp)
target_compile_definitions(rheosweep_series PRIVATE RHEO_SQLITE_EXTENSION)
target_link_libraries(rheosweep_series PRIVATE rheo_common rheo_warnings)
set_target_properties(rheosweep_series PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY
                                                  ${PROJECT_BINARY_DIR}/lib)
install(TARGETS rheosweep_series LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/rheosweep)
# Its Python helper beside it (python/rheosweep_samples.py: enable() registers the extension).
configure_file(${PROJECT_SOURCE_DIR}/python/rheosweep_samples.py
               ${PROJECT_BINARY_DIR}/lib/rheosweep_samples.py COPYONLY)
install(FILES ${PROJECT_SOURCE_DIR}/python/rheosweep_samples.py
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/rheosweep)
