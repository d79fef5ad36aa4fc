# Writes OUT, a header with the text of IDL as palm::record::kPalmIdl (cmake -P).
file(READ "${IDL}" text)
string(FIND "${text}" ")palm_idl\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "idl/palm.idl contains the raw-string delimiter )palm_idl\"")
endif()
file(WRITE "${OUT}.tmp" "#pragma once\n// Generated from idl/palm.idl by nodes/tools/record/embed_idl.cmake: the MCAP schemas' data.\nnamespace palm::record {\ninline constexpr char kPalmIdl[] = R\"palm_idl(${text})palm_idl\";\n}  // namespace palm::record\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
