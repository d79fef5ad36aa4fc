# palm's message types (plain C++ mirrors of idl/palm.idl): what the level stages exchange in one
# process and what the nodes send over DDS. Header-only, no DDS.
add_library(palm_messages INTERFACE)
target_include_directories(palm_messages INTERFACE include)
