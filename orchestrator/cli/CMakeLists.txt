# rheosweep: the command line (docs/cli.md). What the commands print lives in rheo_cli so that
# tests can check it without running the executable.
add_library(rheo_cli STATIC status_view.cpp)
target_include_directories(rheo_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rheo_cli PUBLIC rheo_core PRIVATE rheo_warnings)

add_executable(rheosweep main.cpp analysis_commands.cpp)
target_link_libraries(rheosweep PRIVATE rheo_cli rheo_core CLI11::CLI11 spdlog::spdlog rheo_warnings)
install(TARGETS rheosweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
