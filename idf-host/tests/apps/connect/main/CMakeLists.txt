idf_component_register(SRCS "connect_main.c"
                       PRIV_REQUIRES protocol_examples_common nvs_flash esp_netif)
