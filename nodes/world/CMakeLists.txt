# palm_world: the node as a library (palm_world_node, also run in one process by tests) and its main.
add_library(palm_world_node STATIC world_node.cc)
target_include_directories(palm_world_node PUBLIC include)
target_link_libraries(palm_world_node PUBLIC palm_runtime palm_control_hand PRIVATE palm_warnings)
add_executable(palm_world main.cc)
target_link_libraries(palm_world PRIVATE palm_runtime_alloc_count palm_world_node palm_warnings)
