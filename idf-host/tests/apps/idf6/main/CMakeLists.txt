idf_build_get_property(version IDF_VER)
idf_build_get_property(major IDF_VERSION_MAJOR)
idf_build_get_property(minor IDF_VERSION_MINOR)
idf_component_register(SRCS "main.c" PRIV_REQUIRES esp_timer esp_driver_uart)
target_compile_definitions(${COMPONENT_LIB} PRIVATE
    CMAKE_IDF_VER="${version}" CMAKE_IDF_MAJOR=${major} CMAKE_IDF_MINOR=${minor})
