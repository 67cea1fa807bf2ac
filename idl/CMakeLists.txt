# Topic types, generated at build time by fastddsgen into the build tree (never committed).
set(MESHSENSE_IDL types vehicle measurement estimate mesh health)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/meshsense/msg)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_sources)
set(idl_files)
foreach(name IN LISTS MESHSENSE_IDL)
  list(APPEND idl_files ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  list(APPEND gen_sources ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx)
endforeach()
foreach(name IN LISTS MESHSENSE_IDL)
  add_custom_command(
    OUTPUT ${gen_dir}/${name}.cxx ${gen_dir}/${name}.h
           ${gen_dir}/${name}PubSubTypes.cxx ${gen_dir}/${name}PubSubTypes.h
    COMMAND ${FASTDDSGEN} -replace -I ${CMAKE_CURRENT_SOURCE_DIR} -d ${gen_dir}
            ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl
    DEPENDS ${idl_files}
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
endforeach()

add_library(meshsense_msg STATIC ${gen_sources})
add_library(meshsense::msg ALIAS meshsense_msg)
# Consumers include "meshsense/msg/vehicle.h"; the generated files include each other by bare name.
target_include_directories(meshsense_msg
  PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen
  PRIVATE ${gen_dir})
target_link_libraries(meshsense_msg PUBLIC fastrtps fastcdr)
# Generated code is not ours to warn about.
target_compile_options(meshsense_msg PRIVATE -w)

# The IDL text of every topic file, self-contained, as a header (MCAP schemas, common/mcap).
set(idl_text_header ${CMAKE_CURRENT_BINARY_DIR}/gen/meshsense/msg/idl_text.h)
add_custom_command(
  OUTPUT ${idl_text_header}
  COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${CMAKE_CURRENT_SOURCE_DIR} "-DNAMES=${MESHSENSE_IDL}"
          -DOUT=${idl_text_header} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  DEPENDS ${idl_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  COMMENT "idl_text.h"
  VERBATIM)
add_custom_target(meshsense_idl_text_gen DEPENDS ${idl_text_header})
add_library(meshsense_idl_text INTERFACE)
add_library(meshsense::idl_text ALIAS meshsense_idl_text)
target_include_directories(meshsense_idl_text INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/gen)
add_dependencies(meshsense_idl_text meshsense_idl_text_gen)
