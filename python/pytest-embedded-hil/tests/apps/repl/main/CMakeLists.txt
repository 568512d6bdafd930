idf_component_register(SRCS "repl.c" INCLUDE_DIRS "." REQUIRES console esp_driver_gpio)
