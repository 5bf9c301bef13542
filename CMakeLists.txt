cmake_minimum_required(VERSION 3.25)
project(rheosweep VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(RHEO_BUILD_TESTS "Build the test suite" ON)
option(RHEO_BUILD_BENCH "Build the benchmarks" ON)
option(RHEO_WERROR "Treat warnings in our code as errors" OFF)
option(RHEO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(cmake/RheoWarnings.cmake)
include(cmake/RheoSanitize.cmake)
include(cmake/RheoEmbed.cmake)

find_package(nlohmann_json 3.10 REQUIRED)
find_package(valijson REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS filesystem)
find_package(Threads REQUIRED)
find_package(GSL REQUIRED)  # nonlinear least squares of the analysis (Debian libgsl-dev)
find_package(PkgConfig REQUIRED)
# LAMMPS as a library. Debian's liblammps-dev ships a CMake package whose targets file refers to
# /usr/bin/lmp, which only the `lammps` package installs (53 MB with its data): find_package fails
# on a machine with the library alone. Its pkg-config file needs nothing else, so it comes first;
# a LAMMPS built from source without one is found through its CMake package.
pkg_check_modules(LAMMPS_PC QUIET IMPORTED_TARGET GLOBAL liblammps)
if(LAMMPS_PC_FOUND)
  add_library(LAMMPS::lammps ALIAS PkgConfig::LAMMPS_PC)
else()
  find_package(LAMMPS REQUIRED)
endif()
# zstd compresses the stored time series (docs/database.md, "Time series"; Debian libzstd-dev).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_subdirectory(common)
add_subdirectory(worker)
add_subdirectory(orchestrator)

if(RHEO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(RHEO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rheosweep/schemas)
install(DIRECTORY campaigns/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rheosweep/campaigns)
install(DIRECTORY db/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rheosweep/db)
