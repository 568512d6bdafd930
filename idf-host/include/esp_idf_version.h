/* esp_idf_version.h for the host build: the ESP-IDF version whose behaviour the host runtime
 * follows (see the README's compatibility table). */
#pragma once

#define ESP_IDF_VERSION_MAJOR 5
#define ESP_IDF_VERSION_MINOR 2
#define ESP_IDF_VERSION_PATCH 0
#define ESP_IDF_VERSION_VAL(major, minor, patch) (((major) << 16) | ((minor) << 8) | (patch))
#define ESP_IDF_VERSION ESP_IDF_VERSION_VAL(ESP_IDF_VERSION_MAJOR, ESP_IDF_VERSION_MINOR, ESP_IDF_VERSION_PATCH)

#ifdef __cplusplus
extern "C" {
#endif

/* "v5.2-hil": the version followed, marked as the host build. */
const char *esp_get_idf_version(void);

#ifdef __cplusplus
}
#endif
