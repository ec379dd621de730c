# cmake -DIDL_FILES="a.idl|b.idl" -DOUT_CPP=... -DOUT_DIR=... -P omgidl_schemas.cmake
#
# Writes each message type's MCAP schema (encoding `omgidl`) from idl/: one self-contained IDL
# text per struct, holding every type it references (in declaration order) and nothing else, with
# no comments and no preprocessor lines. The types are named as common/dds registers them on the
# wire (fastddsgen -typeros2): module neuroservo::msg::dds_, type T_, so a schema's name is the
# type name DDS reports and its text declares exactly that name. Foxglove's omgidl parser takes no
# `::`-prefixed names, hex or octal literals or constant expressions: this script stops with an
# error on any construct beyond the plain structs and enums idl/ holds, rather than emit one.
# Output: OUT_DIR/<Type>.idl for each struct, and OUT_CPP, the texts for <neuroservo/msgs/schemas.hpp>.
cmake_minimum_required(VERSION 3.25)

string(REPLACE "|" ";" IDL_FILES "${IDL_FILES}")
set(order "")
foreach(idl IN LISTS IDL_FILES)
  file(READ "${idl}" text)
  string(REGEX REPLACE "//[^\n]*" "" text "${text}")
  string(REGEX REPLACE "/\\*([^*]|\\*+[^*/])*\\*+/" "" text "${text}")
  string(REGEX REPLACE "(^|\n)[ \t]*#[^\n]*" "\\1" text "${text}")
  # CMake lists split on ';': carry the IDL's semicolons as a placeholder.
  string(REPLACE ";" "<SEMI>" text "${text}")
  set(decl_re "(struct|enum)[ \t\r\n]+([A-Za-z_][A-Za-z0-9_]*)[ \t\r\n]*{([^}]*)}[ \t\r\n]*<SEMI>")
  string(REGEX MATCHALL "${decl_re}" decls "${text}")
  foreach(decl IN LISTS decls)
    string(REGEX MATCH "${decl_re}" _ "${decl}")
    set(kind "${CMAKE_MATCH_1}")
    set(name "${CMAKE_MATCH_2}")
    set(body "${CMAKE_MATCH_3}")
    if(DEFINED kind_${name})
      message(FATAL_ERROR "${idl}: type ${name} is declared twice")
    endif()
    if(body MATCHES "0[xX][0-9A-Fa-f]|[^A-Za-z0-9_]0[0-7]|=|::|@")
      message(FATAL_ERROR "${idl}: ${name} uses a literal, a scoped name, an assigned value or "
                          "an annotation that the omgidl schema generator does not carry over")
    endif()
    string(REGEX MATCHALL "\\[[^]]*\\]" bounds "${body}")
    foreach(b IN LISTS bounds)
      if(NOT b MATCHES "^\\[[ \t]*[1-9][0-9]*[ \t]*\\]$")
        message(FATAL_ERROR "${idl}: ${name}: array bound ${b} is not a decimal number")
      endif()
    endforeach()
    set(kind_${name} "${kind}")
    set(body_${name} " ${body} ")
    list(APPEND order "${name}")
  endforeach()
  # Nothing but the module neuroservo { module msg { ... }; }; wrapping may be left.
  string(REGEX REPLACE "${decl_re}" "" rest "${text}")
  string(REGEX REPLACE "module[ \t\r\n]+(neuroservo|msg)[ \t\r\n]*{" "" rest "${rest}")
  string(REGEX REPLACE "}[ \t\r\n]*<SEMI>" "" rest "${rest}")
  string(STRIP "${rest}" rest)
  if(NOT rest STREQUAL "")
    message(FATAL_ERROR "${idl}: the omgidl schema generator takes plain structs and enums in "
                        "module neuroservo::msg only; it does not know: ${rest}")
  endif()
endforeach()

# Rename every type T to T_ (the wire name) and find what each struct references.
foreach(name IN LISTS order)
  set(body "${body_${name}}")
  set(refs_${name} "")
  foreach(other IN LISTS order)
    if(body MATCHES "[^A-Za-z0-9_]${other}[^A-Za-z0-9_]")
      list(APPEND refs_${name} "${other}")
      # Twice: a match consumes the character before the next occurrence.
      foreach(pass 1 2)
        string(REGEX REPLACE "([^A-Za-z0-9_])${other}([^A-Za-z0-9_])" "\\1${other}_\\2" body "${body}")
      endforeach()
    endif()
  endforeach()
  # One member or enumerator per line, indented.
  string(REGEX REPLACE "[ \t\r\n]+" " " body "${body}")
  string(REPLACE "<SEMI>" ";\n" body "${body}")
  string(REGEX REPLACE " *, *" ",\n" body "${body}")
  string(REGEX REPLACE "\n +" "\n" body "${body}")
  string(STRIP "${body}" body)
  string(REPLACE "\n" "\n  " body "${body}")
  string(REPLACE ";" "<SEMI>" body "${body}")
  set(decl_${name} "${kind_${name}} ${name}_ {\n  ${body}\n}<SEMI>\n")
endforeach()

file(MAKE_DIRECTORY "${OUT_DIR}")
set(entries "")
foreach(root IN LISTS order)
  if(NOT kind_${root} STREQUAL "struct")
    continue()
  endif()
  # The closure of the types `root` references.
  set(need "${root}")
  set(todo "${root}")
  while(todo)
    list(POP_FRONT todo t)
    foreach(r IN LISTS refs_${t})
      if(NOT r IN_LIST need)
        list(APPEND need "${r}")
        list(APPEND todo "${r}")
      endif()
    endforeach()
  endwhile()
  set(schema "module neuroservo {\nmodule msg {\nmodule dds_ {\n")
  foreach(t IN LISTS order)  # declaration order: every type after the types it uses
    if(t IN_LIST need)
      string(APPEND schema "${decl_${t}}")
    endif()
  endforeach()
  string(APPEND schema "}<SEMI>\n}<SEMI>\n}<SEMI>\n")
  string(REPLACE "<SEMI>" ";" schema "${schema}")
  file(WRITE "${OUT_DIR}/${root}.idl" "${schema}")
  string(APPEND entries "    {\"${root}\", \"neuroservo::msg::dds_::${root}_\", R\"omgidl(${schema})omgidl\"},\n")
endforeach()

file(WRITE "${OUT_CPP}.tmp" "// Generated by idl/omgidl_schemas.cmake from idl/*.idl; do not edit.
#include <neuroservo/msgs/schemas.hpp>

#include <stdexcept>
#include <string>

namespace neuroservo::msgs {
namespace {
const OmgIdlSchema kSchemas[] = {
${entries}};
}  // namespace

std::span<const OmgIdlSchema> omgidl_schemas() { return kSchemas; }

const OmgIdlSchema& omgidl_schema(std::string_view message) {
  for (const auto& s : kSchemas) {
    if (s.message == message) return s;
  }
  throw std::out_of_range(\"omgidl schema: no message type '\" + std::string(message) +
                          \"' in idl/\");
}
}  // namespace neuroservo::msgs
")
file(COPY_FILE "${OUT_CPP}.tmp" "${OUT_CPP}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT_CPP}.tmp")
