idf_component_register(SRCS "broken.c" INCLUDE_DIRS ".")
