# idf-host: ESP-IDF's component API on the host. idf_component_register makes the component's
# library ${COMPONENT_LIB} (__idf_<name>: static, or INTERFACE without sources) from every
# argument ESP-IDF documents; idf_component_get_property / idf_component_set_property;
# EMBED_FILES / EMBED_TXTFILES and target_add_binary_data give ESP-IDF's _binary_<name>_start /
# _end symbols; a component directory without a CMakeLists.txt is built like a PlatformIO
# library (every .c under it, its include dirs visible to the whole app).

function(idf_component_set_property component property value)
    cmake_parse_arguments(_ "APPEND" "" "" ${ARGN})
    if(__APPEND)
        set_property(GLOBAL APPEND PROPERTY __IDF_COMPONENT_${component}_${property} ${value})
    else()
        set_property(GLOBAL PROPERTY __IDF_COMPONENT_${component}_${property} ${value})
    endif()
endfunction()

function(idf_component_get_property var component property)
    cmake_parse_arguments(_ "GENERATOR_EXPRESSION" "" "" ${ARGN})
    get_property(known GLOBAL PROPERTY __IDF_COMPONENT_${component}_COMPONENT_LIB SET)
    if(NOT known)
        message(FATAL_ERROR " idf_component_get_property: no component `${component}` "
            "(in ${CMAKE_CURRENT_LIST_FILE})")
    endif()
    get_property(value GLOBAL PROPERTY __IDF_COMPONENT_${component}_${property})
    set(${var} "${value}" PARENT_SCOPE)
endfunction()

# Properties every component has, set when it is found.
function(__hil_component_declare name dir)
    idf_component_set_property(${name} COMPONENT_NAME ${name})
    idf_component_set_property(${name} COMPONENT_DIR "${dir}")
    idf_component_set_property(${name} COMPONENT_LIB __idf_${name})
    idf_component_set_property(${name} COMPONENT_ALIAS idf::${name})
    idf_component_set_property(${name} COMPONENT_TARGET __idf_${name})
endfunction()

# Embeds `file` into `target` as ESP-IDF's data_file_embed_asm.cmake does: symbols <name>,
# _binary_<name>_start, _binary_<name>_end (after a NUL for TEXT) and <name>_length (32 bits).
function(__hil_embed target file type)
    get_filename_component(path "${file}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    if(NOT EXISTS "${path}")
        message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: embedded file `${file}` does not exist")
    endif()
    get_filename_component(base "${path}" NAME)
    string(MAKE_C_IDENTIFIER "${base}" var)
    set(nul "")
    set(length "_binary_${var}_end - _binary_${var}_start")
    if(type STREQUAL "TEXT")
        set(nul "  .byte 0\\n")
        string(APPEND length " - 1")
    endif()
    set(out "${CMAKE_CURRENT_BINARY_DIR}/embed/${var}.c")
    file(WRITE "${out}"
        "/* ${path}, embedded by idf-host (ESP-IDF's EMBED_FILES symbols) */\n"
        "__asm__(\"  .section .rodata.embedded, \\\"a\\\"\\n\"\n"
        "        \"  .global ${var}\\n  .global _binary_${var}_start\\n\"\n"
        "        \"  .global _binary_${var}_end\\n  .global ${var}_length\\n\"\n"
        "        \"${var}:\\n_binary_${var}_start:\\n\"\n"
        "        \"  .incbin \\\"${path}\\\"\\n\"\n"
        "        \"${nul}_binary_${var}_end:\\n\"\n"
        "        \"  .balign 4\\n${var}_length:\\n\"\n"
        "        \"  .long ${length}\\n\"\n"
        "        \"  .previous\\n\");\n")
    set_source_files_properties("${out}" PROPERTIES OBJECT_DEPENDS "${path}")
    target_sources(${target} PRIVATE "${out}")
endfunction()

# ESP-IDF's target_add_binary_data(target file BINARY|TEXT).
function(target_add_binary_data target file type)
    __hil_embed(${target} "${file}" ${type})
endfunction()

# Whether `requirement` names a component of this build or of ESP-IDF; an error otherwise
# (only once every component is known: the generate stage).
function(__hil_check_requirement requirement)
    get_property(app_components GLOBAL PROPERTY __HIL_COMPONENTS)
    if(requirement STREQUAL "protocol_examples_common")
        set_property(GLOBAL PROPERTY __HIL_USES_EXAMPLES_COMMON ON)
    endif()
    if(requirement IN_LIST app_components OR requirement IN_LIST HIL_IDF_COMPONENT_NAMES)
        return()
    endif()
    if(HIL_STAGE STREQUAL "generate")
        string(REPLACE ";" ", " names "${app_components}")
        message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: component `${COMPONENT_NAME}` requires "
            "`${requirement}`, which is neither a component of this app (${names}) nor one of "
            "ESP-IDF's")
    endif()
endfunction()

function(idf_component_register)
    set(options WHOLE_ARCHIVE)
    set(single KCONFIG KCONFIG_PROJBUILD)
    set(multi SRCS SRC_DIRS EXCLUDE_SRCS INCLUDE_DIRS PRIV_INCLUDE_DIRS LDFRAGMENTS REQUIRES
        PRIV_REQUIRES REQUIRED_IDF_TARGETS EMBED_FILES EMBED_TXTFILES)
    cmake_parse_arguments(_ "${options}" "${single}" "${multi}" ${ARGN})
    if(__UNPARSED_ARGUMENTS)
        message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: idf_component_register: unknown "
            "arguments `${__UNPARSED_ARGUMENTS}`")
    endif()
    set(name ${COMPONENT_NAME})
    set(lib ${COMPONENT_LIB})
    if(__REQUIRED_IDF_TARGETS AND NOT "esp32" IN_LIST __REQUIRED_IDF_TARGETS)
        string(REPLACE ";" ", " targets "${__REQUIRED_IDF_TARGETS}")
        message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: component `${name}` supports only "
            "${targets}; the host build is esp32")
    endif()
    set(sources "")
    foreach(src ${__SRCS})
        get_filename_component(src "${src}" ABSOLUTE BASE_DIR "${COMPONENT_DIR}")
        list(APPEND sources "${src}")
    endforeach()
    foreach(dir ${__SRC_DIRS})
        get_filename_component(dir "${dir}" ABSOLUTE BASE_DIR "${COMPONENT_DIR}")
        if(NOT IS_DIRECTORY "${dir}")
            message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: SRC_DIRS `${dir}` is not a directory")
        endif()
        file(GLOB found LIST_DIRECTORIES false
            "${dir}/*.c" "${dir}/*.cpp" "${dir}/*.cc" "${dir}/*.cxx" "${dir}/*.S" "${dir}/*.s")
        list(SORT found)
        list(APPEND sources ${found})
    endforeach()
    foreach(src ${__EXCLUDE_SRCS})
        get_filename_component(src "${src}" ABSOLUTE BASE_DIR "${COMPONENT_DIR}")
        list(REMOVE_ITEM sources "${src}")
    endforeach()
    foreach(src ${sources})
        if(src MATCHES "\\.(cpp|cc|cxx|S|s)$")
            file(RELATIVE_PATH rel "${COMPONENT_DIR}" "${src}")
            message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: `${rel}`: the host build compiles "
                "C only (.c), not C++ or assembly")
        endif()
    endforeach()

    # headers and other files a glob brings are listed, not compiled (as on ESP-IDF)
    set(compiled ${sources})
    list(FILTER compiled INCLUDE REGEX "\\.c$")
    if(compiled OR __EMBED_FILES OR __EMBED_TXTFILES)
        add_library(${lib} STATIC ${sources})
        set(public PUBLIC)
        set(private PRIVATE)
        idf_build_get_property(options COMPILE_OPTIONS)
        idf_build_get_property(c_options C_COMPILE_OPTIONS)
        idf_build_get_property(definitions COMPILE_DEFINITIONS)
        target_compile_options(${lib} PRIVATE ${options} ${c_options})
        target_compile_definitions(${lib} PRIVATE ${definitions})
    else()
        add_library(${lib} INTERFACE)
        set(public INTERFACE)
        set(private INTERFACE)
    endif()
    add_library(idf::${name} ALIAS ${lib})
    foreach(kind INCLUDE_DIRS PRIV_INCLUDE_DIRS)
        set(scope ${public})
        if(kind STREQUAL "PRIV_INCLUDE_DIRS")
            set(scope ${private})
        endif()
        foreach(dir ${__${kind}})
            get_filename_component(dir "${dir}" ABSOLUTE BASE_DIR "${COMPONENT_DIR}")
            if(NOT IS_DIRECTORY "${dir}")
                message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: ${kind} `${dir}` is not a "
                    "directory")
            endif()
            target_include_directories(${lib} ${scope} "${dir}")
            idf_component_set_property(${name} ${kind} "${dir}" APPEND)
        endforeach()
    endforeach()
    foreach(kind REQUIRES PRIV_REQUIRES)
        set(scope ${public})
        if(kind STREQUAL "PRIV_REQUIRES")
            set(scope ${private})
        endif()
        foreach(requirement ${__${kind}})
            __hil_check_requirement(${requirement})
            if(TARGET __idf_${requirement} OR requirement IN_LIST HIL_APP_COMPONENTS)
                target_link_libraries(${lib} ${scope} __idf_${requirement})
            endif()
        endforeach()
        idf_component_set_property(${name} ${kind} "${__${kind}}")
    endforeach()
    foreach(kind KCONFIG KCONFIG_PROJBUILD)
        if(__${kind})
            get_filename_component(file "${__${kind}}" ABSOLUTE BASE_DIR "${COMPONENT_DIR}")
            if(NOT EXISTS "${file}")
                message(FATAL_ERROR " ${CMAKE_CURRENT_LIST_FILE}: ${kind} `${file}` does not exist")
            endif()
            idf_component_set_property(${name} ${kind} "${file}")
        endif()
    endforeach()
    if(__LDFRAGMENTS AND HIL_STAGE STREQUAL "generate")
        message(NOTICE "idf-host: ${CMAKE_CURRENT_LIST_FILE}: LDFRAGMENTS ${__LDFRAGMENTS} "
            "ignored (linker fragments place code in the ESP32's memories; the host links as usual)")
    endif()
    idf_component_set_property(${name} WHOLE_ARCHIVE ${__WHOLE_ARCHIVE})
    idf_component_set_property(${name} SRCS "${sources}")
    idf_component_set_property(${name} REGISTERED ON)
    foreach(file ${__EMBED_FILES})
        __hil_embed(${lib} "${file}" BINARY)
    endforeach()
    foreach(file ${__EMBED_TXTFILES})
        __hil_embed(${lib} "${file}" TEXT)
    endforeach()
endfunction()

# A directory without a CMakeLists.txt (PlatformIO's src/ and lib/*, or such a component):
# every .c under it but examples, tests and build output, all linked (WHOLE_ARCHIVE); `dir`,
# `dir/include` and, with `with_src`, `dir/src` are include directories of the whole app
# (`__HIL_GLOBAL_INCLUDES`).
function(__hil_legacy_include_dirs dir with_src)
    foreach(sub "" "/include")
        if(IS_DIRECTORY "${dir}${sub}")
            set_property(GLOBAL APPEND PROPERTY __HIL_GLOBAL_INCLUDES "${dir}${sub}")
        endif()
    endforeach()
    if(with_src AND IS_DIRECTORY "${dir}/src")
        set_property(GLOBAL APPEND PROPERTY __HIL_GLOBAL_INCLUDES "${dir}/src")
    endif()
endfunction()

function(__hil_legacy_component name dir)
    file(GLOB_RECURSE found LIST_DIRECTORIES false "${dir}/*.c")
    list(SORT found)
    set(sources "")
    foreach(src ${found})
        file(RELATIVE_PATH rel "${dir}" "${src}")
        if(NOT "/${rel}" MATCHES "/(examples|example|test|tests|\\.pio|build|\\.[^/]*)/")
            list(APPEND sources "${src}")
        endif()
    endforeach()
    if(sources)
        add_library(__idf_${name} STATIC ${sources})
    else()
        add_library(__idf_${name} INTERFACE)
    endif()
    add_library(idf::${name} ALIAS __idf_${name})
    # every object linked, as the host build always did with such directories
    idf_component_set_property(${name} WHOLE_ARCHIVE ON)
endfunction()
