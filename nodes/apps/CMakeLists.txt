# One folder per executable: <name>_node.{h,cc} (the node as a library, also run in one process by
# tests) and main.cc. palm_run needs no DDS; the others are nodes on DDS.
add_subdirectory(run)
if(PALM_WITH_DDS)
  add_subdirectory(world)
  add_subdirectory(planner)
  add_subdirectory(coordinator)
  add_subdirectory(finger)
  add_subdirectory(modbot_world_emulator)
  add_subdirectory(dxl_world_emulator)
endif()
