idf_component_register(SRCS "main.c" PRIV_REQUIRES protocol_examples_common nvs_flash esp_netif esp_wifi)
