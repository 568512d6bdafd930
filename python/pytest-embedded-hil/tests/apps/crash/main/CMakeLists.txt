idf_component_register(SRCS "crash.c" INCLUDE_DIRS ".")
