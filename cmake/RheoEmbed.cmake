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
