/* ESP-IDF's esp_random.h (components/esp_hw_support/include/esp_random.h): random numbers. On the
 * host a fixed xorshift sequence, the same in every run, so runs on the virtual clock repeat. */
#pragma once
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The next 32 random bits. */
uint32_t esp_random(void);
/* Fills `buf` with `len` random bytes. */
void esp_fill_random(void *buf, size_t len);

#ifdef __cplusplus
}
#endif
