idf_component_register(SRCS "main.c"
                       PRIV_REQUIRES blinker protocol_examples_common)
