idf_component_register(SRCS "uart_echo.c" INCLUDE_DIRS ".")
