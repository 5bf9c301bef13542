# rheosweep: the command line (docs/cli.md). What the commands print lives in rheo_cli so that
# tests can check it without running the executable: status_view (the Store's status),
# plan_view (`plan`), placement_view (targets of `status`), remaining_cost (both).
add_library(rheo_cli STATIC
  status_view.cpp
  plan_view.cpp
  placement_view.cpp
  remaining_cost.cpp
)
target_include_directories(rheo_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rheo_cli PUBLIC rheo_core PRIVATE rheo_warnings)

# One file per command (<name>_command.cpp; fit, plot and report in analysis_commands.cpp);
# main.cpp assembles the CLI11 app and dispatches.
add_executable(rheosweep
  main.cpp
  validate_command.cpp
  plan_command.cpp
  run_command.cpp
  status_command.cpp
  query_command.cpp
  export_command.cpp
  reanalyze_command.cpp
  analysis_commands.cpp
  database_reads.cpp
  logging.cpp
)
target_link_libraries(rheosweep PRIVATE rheo_cli rheo_core CLI11::CLI11 spdlog::spdlog rheo_warnings)
install(TARGETS rheosweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
