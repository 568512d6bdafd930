idf_component_register(SRCS "helper.c" INCLUDE_DIRS ".")
