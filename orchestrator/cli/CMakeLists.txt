# rheosweep: the command line (docs/cli.md).
add_executable(rheosweep main.cpp analysis_commands.cpp)
target_link_libraries(rheosweep PRIVATE rheo_core CLI11::CLI11 spdlog::spdlog rheo_warnings)
install(TARGETS rheosweep RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
