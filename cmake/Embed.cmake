# understory_embed(OUT_VAR SYMBOL FILE): generate a .c file embedding FILE as
# `const unsigned char SYMBOL[]` + `SYMBOL_len`; appends the .c path to OUT_VAR.
function(understory_embed out_var symbol file)
  get_filename_component(abs "${file}" ABSOLUTE)
  set(out_c "${CMAKE_CURRENT_BINARY_DIR}/embed_${symbol}.c")
  add_custom_command(OUTPUT "${out_c}"
    COMMAND bin2c ${symbol} "${abs}" "${out_c}"
    DEPENDS bin2c "${abs}"
    COMMENT "Embedding ${file}" VERBATIM)
  set(${out_var} ${${out_var}} "${out_c}" PARENT_SCOPE)
endfunction()
