idf_component_register(SRC_DIRS "."
                       EXCLUDE_SRCS "broken.c"
                       INCLUDE_DIRS ".")
