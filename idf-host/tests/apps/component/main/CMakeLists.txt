# main.c only: stray.c is an old draft that does not compile
idf_component_register(SRCS "main.c"
                       PRIV_REQUIRES odometry filters)
