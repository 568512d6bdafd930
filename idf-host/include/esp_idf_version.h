/* esp_idf_version.h for the host build: the ESP-IDF version whose API the host runtime follows,
 * CONFIG_HIL_IDF_VERSION (5.2 unless the app declares another; see the README's compatibility
 * table), from sdkconfig.h. */
#pragma once

#define ESP_IDF_VERSION_MAJOR CONFIG_HIL_IDF_VERSION_MAJOR
#define ESP_IDF_VERSION_MINOR CONFIG_HIL_IDF_VERSION_MINOR
#define ESP_IDF_VERSION_PATCH CONFIG_HIL_IDF_VERSION_PATCH
#define ESP_IDF_VERSION_VAL(major, minor, patch) (((major) << 16) | ((minor) << 8) | (patch))
#define ESP_IDF_VERSION ESP_IDF_VERSION_VAL(ESP_IDF_VERSION_MAJOR, ESP_IDF_VERSION_MINOR, ESP_IDF_VERSION_PATCH)

#ifdef __cplusplus
extern "C" {
#endif

/* "v5.2-hil" (IDF_VER): the version followed, marked as the host build. */
const char *esp_get_idf_version(void);

#ifdef __cplusplus
}
#endif
