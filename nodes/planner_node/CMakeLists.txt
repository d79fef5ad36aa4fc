# The executable is palm_planner; the target name palm_planner is the level library's.
add_executable(palm_planner_node planner_node.cc)
set_target_properties(palm_planner_node PROPERTIES OUTPUT_NAME palm_planner)
target_link_libraries(palm_planner_node PRIVATE palm_node palm_hand palm_warnings)
