# palm_planner: the node as a library (palm_planner_node_lib) and its main. The executable's target
# is palm_planner_node (palm_control_planner is the level library's), its file palm_planner.
add_library(palm_planner_node_lib STATIC planner_node.cc)
target_include_directories(palm_planner_node_lib PUBLIC include)
target_link_libraries(palm_planner_node_lib PUBLIC palm_runtime palm_control_hand PRIVATE palm_warnings)
add_executable(palm_planner_node main.cc)
set_target_properties(palm_planner_node PROPERTIES OUTPUT_NAME palm_planner)
target_link_libraries(palm_planner_node PRIVATE palm_runtime_alloc_count palm_planner_node_lib palm_warnings)
