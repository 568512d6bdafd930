idf_component_register(SRCS "chipinfo.c"
                       PRIV_REQUIRES spi_flash esp_hw_support lwip)
