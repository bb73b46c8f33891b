# Writes a C++ header that embeds a file (run with cmake -P):
#   -DMODE=SPV  -DINPUT=x.spv -DOUTPUT=x_spv.h -DNAME=kXSpv
#     -> inline constexpr uint32_t kXSpv[] = {...};  (SPIR-V words)
#   -DMODE=TEXT -DINPUT=x.cl  -DOUTPUT=x_cl.h  -DNAME=kXCl -DINCLUDE_DIR=dir
#     -> inline constexpr char kXCl[] = R"...";  with each
#        #include "name.h" of INCLUDE_DIR replaced by that file's text, so
#        the run-time compiler needs no include path.
# Script mode starts with no policies: IN_LIST and while() need 3.20 rules.
cmake_minimum_required(VERSION 3.20)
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
  # Inline includes of INCLUDE_DIR, nested ones too, each file once (the
  # headers have include guards; later copies would be empty).
  set(seen "")
  string(REGEX MATCH "#include \"[A-Za-z0-9_]+\\.h\"" inc "${text}")
  while(NOT "${inc}" STREQUAL "")
    string(REGEX REPLACE "#include \"([A-Za-z0-9_]+\\.h)\"" "\\1" name "${inc}")
    if(name IN_LIST seen)
      set(header "")
    else()
      file(READ "${INCLUDE_DIR}/${name}" header)
      list(APPEND seen "${name}")
    endif()
    string(FIND "${text}" "${inc}" at)
    string(LENGTH "${inc}" inc_length)
    string(SUBSTRING "${text}" 0 ${at} before)
    math(EXPR after_at "${at} + ${inc_length}")
    string(SUBSTRING "${text}" ${after_at} -1 after)
    set(text "${before}${header}${after}")
    string(REGEX MATCH "#include \"[A-Za-z0-9_]+\\.h\"" inc "${text}")
  endwhile()
  file(WRITE "${OUTPUT}"
       "// Generated from ${INPUT} by cmake/EmbedFile.cmake. Do not edit.\n"
       "#pragma once\n"
       "inline constexpr char ${NAME}[] = R\"obsfm_source(${text})obsfm_source\";\n")
else()
  message(FATAL_ERROR "EmbedFile.cmake: MODE must be SPV or TEXT")
endif()
