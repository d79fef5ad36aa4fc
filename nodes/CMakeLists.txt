# Message types and level libraries (no DDS) first, then the DDS seam and the executables.
add_subdirectory(messages)
add_subdirectory(planner)
add_subdirectory(coordinator)
add_subdirectory(finger)
if(PALM_WITH_DDS)
  add_subdirectory(transport)
endif()
