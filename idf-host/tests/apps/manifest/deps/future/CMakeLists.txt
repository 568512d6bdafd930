# never part of the build on an esp32 with ESP-IDF 5.2 (its rule says so): it does not compile
idf_component_register(SRCS "broken.c")
