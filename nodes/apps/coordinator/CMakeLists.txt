# palm_coordinator: the node as a library (palm_apps_coordinator, also run in one process by tests)
# and its main.
add_library(palm_apps_coordinator STATIC coordinator_node.cc)
target_include_directories(palm_apps_coordinator PUBLIC include)
target_link_libraries(palm_apps_coordinator PUBLIC palm_runtime palm_control_hand PRIVATE palm_warnings)
add_executable(palm_coordinator main.cc)
target_link_libraries(palm_coordinator PRIVATE palm_runtime_alloc_count palm_apps_coordinator palm_warnings)
