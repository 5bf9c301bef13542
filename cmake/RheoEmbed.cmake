# rheo_embed_text(TARGET SYMBOL FILE): compiles FILE's text into TARGET as
#   namespace rheo::embedded { extern const char* const SYMBOL; }
# so executables never depend on finding the schemas at run time.
function(rheo_embed_text target symbol file)
  set(out "${CMAKE_CURRENT_BINARY_DIR}/embedded_${symbol}.cpp")
  add_custom_command(
    OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -DIN=${file} -DOUT=${out} -DSYMBOL=${symbol}
            -P ${PROJECT_SOURCE_DIR}/cmake/RheoEmbedScript.cmake
    DEPENDS "${file}" ${PROJECT_SOURCE_DIR}/cmake/RheoEmbedScript.cmake
    COMMENT "Embedding ${file}")
  target_sources(${target} PRIVATE "${out}")
endfunction()

# rheo_embed_header(TARGET HEADER NAME FILE [NAME FILE ...]): generates HEADER (a file name)
# in the build tree with, per pair,
#   namespace rheo::embedded { inline constexpr std::string_view NAME; }  // FILE's bytes
# and puts its folder on TARGET's private include path. Used for the Slurm batch script
# templates, kept as real .sh files in the source tree.
function(rheo_embed_header target header)
  set(out_dir "${CMAKE_CURRENT_BINARY_DIR}/generated")
  set(out "${out_dir}/${header}")
  set(pairs "")
  set(files "")
  set(args ${ARGN})
  list(LENGTH args count)
  math(EXPR last "${count} - 1")
  foreach(i RANGE 0 ${last} 2)
    math(EXPR j "${i} + 1")
    list(GET args ${i} name)
    list(GET args ${j} file)
    get_filename_component(file "${file}" ABSOLUTE)
    list(APPEND pairs "${name}=${file}")
    list(APPEND files "${file}")
  endforeach()
  string(REPLACE ";" "|" pairs_arg "${pairs}")  # one argument; the script splits it
  add_custom_command(
    OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} "-DPAIRS=${pairs_arg}" -DOUT=${out}
            -P ${PROJECT_SOURCE_DIR}/cmake/RheoEmbedHeaderScript.cmake
    DEPENDS ${files} ${PROJECT_SOURCE_DIR}/cmake/RheoEmbedHeaderScript.cmake
    COMMENT "Embedding ${header}"
    VERBATIM)
  # The rule belongs to a custom target of this directory (TARGET may be defined elsewhere);
  # TARGET builds after it, and ninja's header dependencies rebuild what includes HEADER.
  string(MAKE_C_IDENTIFIER "${target}_${header}" generate_target)
  add_custom_target(${generate_target} DEPENDS "${out}")
  add_dependencies(${target} ${generate_target})
  target_include_directories(${target} PRIVATE "${out_dir}")
endfunction()
