# Writes a C++ header that embeds a file (run with cmake -P):
#   -DMODE=SPV  -DINPUT=x.spv -DOUTPUT=x_spv.h -DNAME=kXSpv
#     -> inline constexpr uint32_t kXSpv[] = {...};  (SPIR-V words)
#   -DMODE=TEXT -DINPUT=x.cl  -DOUTPUT=x_cl.h  -DNAME=kXCl -DINCLUDE_DIR=dir
#     -> inline constexpr char kXCl[] = R"...";  with each
#        #include "name.h" of INCLUDE_DIR replaced by that file's text, so
#        the run-time compiler needs no include path.
if(MODE STREQUAL "SPV")
  file(READ "${INPUT}" hex HEX)
  string(LENGTH "${hex}" length)
  math(EXPR words "${length} / 8")
  set(body "")
  set(i 0)
  while(i LESS words)
    math(EXPR offset "${i} * 8")
    string(SUBSTRING "${hex}" ${offset} 8 w)
    # Little-endian bytes to one word.
    string(SUBSTRING "${w}" 0 2 b0)
    string(SUBSTRING "${w}" 2 2 b1)
    string(SUBSTRING "${w}" 4 2 b2)
    string(SUBSTRING "${w}" 6 2 b3)
    string(APPEND body "0x${b3}${b2}${b1}${b0}u,")
    math(EXPR i "${i} + 1")
    math(EXPR col "${i} % 8")
    if(col EQUAL 0)
      string(APPEND body "\n")
    endif()
  endwhile()
  file(WRITE "${OUTPUT}"
       "// Generated from ${INPUT} by cmake/EmbedFile.cmake. Do not edit.\n"
       "#pragma once\n#include <cstdint>\n"
       "inline constexpr uint32_t ${NAME}[] = {\n${body}};\n")
elseif(MODE STREQUAL "TEXT")
  file(READ "${INPUT}" text)
  string(REGEX MATCHALL "#include \"[A-Za-z0-9_]+\\.h\"" includes "${text}")
  foreach(inc IN LISTS includes)
    string(REGEX REPLACE "#include \"([A-Za-z0-9_]+\\.h)\"" "\\1" name "${inc}")
    file(READ "${INCLUDE_DIR}/${name}" header)
    string(REPLACE "${inc}" "${header}" text "${text}")
  endforeach()
  file(WRITE "${OUTPUT}"
       "// Generated from ${INPUT} by cmake/EmbedFile.cmake. Do not edit.\n"
       "#pragma once\n"
       "inline constexpr char ${NAME}[] = R\"obsfm_source(${text})obsfm_source\";\n")
else()
  message(FATAL_ERROR "EmbedFile.cmake: MODE must be SPV or TEXT")
endif()
