# rheo_core: campaign, store, scheduler, executors. Sources are added by the subdirectories.
add_library(rheo_core STATIC version.cpp)
target_compile_definitions(rheo_core PRIVATE RHEO_VERSION="${PROJECT_VERSION}")
target_include_directories(rheo_core PUBLIC include)
target_link_libraries(rheo_core
  PUBLIC rheo_common nlohmann_json::nlohmann_json
  PRIVATE valijson SQLite::SQLite3 spdlog::spdlog Boost::filesystem Threads::Threads GSL::gsl
          rheo_warnings)
add_subdirectory(campaign)
add_subdirectory(store)
add_subdirectory(sched)
add_subdirectory(placement)
add_subdirectory(run)
add_subdirectory(local)
add_subdirectory(slurm)
add_subdirectory(cli)
add_subdirectory(analysis)
