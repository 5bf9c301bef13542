# placement: what to run next and what the rest will cost. placement.cpp decides a state's
# probes from its results (pure: target-I probes, further realizations, the arrest boundary);
# placement_driver.cpp applies those decisions to the Store during a run; cost_model.cpp
# estimates the remaining cost from the finished runs (plan --db, status).
target_sources(rheo_core PRIVATE placement.cpp placement_driver.cpp cost_model.cpp)
