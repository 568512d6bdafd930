idf_component_register(SRCS "blinker.c" INCLUDE_DIRS include PRIV_REQUIRES helper)
