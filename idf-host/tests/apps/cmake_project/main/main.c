/* Prints what the CMake logic decided: the sources compiled, the defines given to
 * ${COMPONENT_LIB}, the build property, the embedded files and the gauge component. */
#include <stdint.h>
#include <stdio.h>
#include "parts.h"
#include "gauge.h"

extern const uint8_t blob_start[] asm("_binary_blob_bin_start");
extern const uint8_t blob_end[] asm("_binary_blob_bin_end");
extern const char hello_start[] asm("_binary_hello_txt_start");
extern const char hello_end[] asm("_binary_hello_txt_end");
extern const uint32_t hello_txt_length;

void app_main(void) {
    printf("target: %s\n", esp32_only());
    printf("parts: %s %s\n", part_alpha(), part_beta());
    printf("sources: %d, component: %s, idf: %s\n", N_SOURCES, THIS_COMPONENT, IDF_VERSION_TEXT);
    printf("build property: %d\n", FROM_BUILD_PROPERTY);
    printf("blob: %d bytes, first 0x%02x, last 0x%02x\n", (int)(blob_end - blob_start),
           blob_start[0], blob_end[-1]);
    printf("hello: %d bytes + NUL, length %u: %s", (int)(hello_end - hello_start) - 1,
           (unsigned)hello_txt_length, hello_start);
    printf("gauge: %d\n", gauge_read());
}
