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
