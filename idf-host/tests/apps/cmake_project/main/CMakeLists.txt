# Sources picked by CMake logic: a target test, a loop, a function.
idf_build_get_property(target IDF_TARGET)
idf_build_get_property(version IDF_VER)
set(srcs "main.c")
if(target STREQUAL "esp32")
    list(APPEND srcs "esp32_only.c")
else()
    list(APPEND srcs "does_not_exist.c")
endif()
foreach(part alpha beta)
    list(APPEND srcs "parts/${part}.c")
endforeach()
function(count_items out)
    list(LENGTH ARGN n)
    set(${out} ${n} PARENT_SCOPE)
endfunction()
count_items(n_sources ${srcs})

idf_component_register(SRCS ${srcs}
                       INCLUDE_DIRS "."
                       EMBED_FILES "data/blob.bin"
                       EMBED_TXTFILES "data/hello.txt"
                       LDFRAGMENTS "linker.lf"
                       PRIV_REQUIRES esp_timer gauge)
target_compile_options(${COMPONENT_LIB} PRIVATE "-DIDF_VERSION_TEXT=\"${version}\"")
target_compile_definitions(${COMPONENT_LIB} PRIVATE
    N_SOURCES=${n_sources} THIS_COMPONENT="${COMPONENT_NAME}")
