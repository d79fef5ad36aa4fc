# palm_world: the node as a library (palm_apps_world, also run in one process by tests) and its main.
add_library(palm_apps_world STATIC world_node.cc)
target_include_directories(palm_apps_world PUBLIC include)
target_link_libraries(palm_apps_world PUBLIC palm_runtime palm_control_hand PRIVATE palm_warnings)
add_executable(palm_world main.cc)
target_link_libraries(palm_world PRIVATE palm_runtime_alloc_count palm_apps_world palm_warnings)
