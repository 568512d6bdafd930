idf_component_register(SRCS "udp_echo.c" INCLUDE_DIRS ".")
