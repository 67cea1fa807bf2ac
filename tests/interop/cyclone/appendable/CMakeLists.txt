# The same Cyclone peer built from our IDL with every struct @appendable instead of @final: what a
# newer generator assumes for a struct with no annotation (the XTypes default). Its writers pick
# XCDR2, which our readers refuse (dds_interop_test, docs/topics.md "Extensibility").
set(idl_dir ${CMAKE_CURRENT_BINARY_DIR}/idl)
set(appendable_idl)
foreach(name types vehicle measurement estimate mesh health)
  set(src ${PROJECT_SOURCE_DIR}/idl/${name}.idl)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${src})
  file(READ ${src} text)
  string(REPLACE "@final struct" "@appendable struct" text "${text}")
  set(out ${idl_dir}/${name}.idl)
  set(old "")
  if(EXISTS ${out})
    file(READ ${out} old)
  endif()
  if(NOT old STREQUAL text)  # rewritten only when it changed, so idlc reruns only then
    file(WRITE ${out} "${text}")
  endif()
  list(APPEND appendable_idl ${out})
endforeach()
idlc_generate(TARGET meshsense_cyclone_msg_appendable FILES ${appendable_idl} INCLUDES ${idl_dir})

add_executable(meshsense-cyclone-peer-appendable ../cyclone_peer.c)
target_compile_options(meshsense-cyclone-peer-appendable PRIVATE -Wall -Wextra)
target_link_libraries(meshsense-cyclone-peer-appendable
  PRIVATE meshsense_cyclone_msg_appendable CycloneDDS::ddsc)
set_target_properties(meshsense-cyclone-peer-appendable PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${MESHSENSE_BIN_DIR}
  C_STANDARD 11
  C_EXTENSIONS ON)
