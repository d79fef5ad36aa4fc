# palm_planner: the node as a library (palm_apps_planner, also run in one process by tests) and its
# main.
add_library(palm_apps_planner STATIC planner_node.cc)
target_include_directories(palm_apps_planner PUBLIC include)
target_link_libraries(palm_apps_planner PUBLIC palm_runtime palm_control_hand PRIVATE palm_warnings)
add_executable(palm_planner main.cc)
target_link_libraries(palm_planner PRIVATE palm_runtime_alloc_count palm_apps_planner palm_warnings)
