# The tools beside the node set: record and replay (MCAP), the Foxglove live view, the live monitor
# and the plot of a run's CSV (plot/palm_plot.py, installed as palm_plot).
add_subdirectory(record)
add_subdirectory(foxglove)
if(PALM_WITH_DDS)
  add_subdirectory(monitor)
endif()
