# A component from EXTRA_COMPONENT_DIRS whose sources come from a function, with its own
# Kconfig file name and a define that depends on a CONFIG_ value and its project_include.cmake.
function(gauge_sources out)
    set(${out} "gauge.c" PARENT_SCOPE)
endfunction()
gauge_sources(srcs)
idf_component_register(SRCS ${srcs}
                       INCLUDE_DIRS include
                       KCONFIG Kconfig.gauge
                       REQUIRES log)
if(CONFIG_GAUGE_SCALE GREATER 5)
    target_compile_definitions(${COMPONENT_LIB} PRIVATE GAUGE_BIG=1)
endif()
target_compile_definitions(${COMPONENT_LIB} PRIVATE GAUGE_OFFSET=${GAUGE_OFFSET})
