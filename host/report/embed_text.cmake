# Turns a text file into one C++ source that holds it as a string constant (the viewer's script,
# as shaders/embed.cmake embeds the shaders). -DIN=<file> -DOUT=<file.cpp> -DNAME=<symbol>
file(READ "${IN}" text)
string(FIND "${text}" ")EMBED\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} holds the raw string's end marker )EMBED\"")
endif()
file(WRITE "${OUT}" "// Generated from ${IN} by host/report/embed_text.cmake; do not edit.\n#include \"host/report/viewer_script.hpp\"\n\nnamespace nrmf::report {\n\nconst char* const ${NAME} = R\"EMBED(${text})EMBED\";\n\n}  // namespace nrmf::report\n")
