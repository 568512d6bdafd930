idf_component_register(SRCS "src/odometry.c"
                       INCLUDE_DIRS "include"
                       REQUIRES log)
