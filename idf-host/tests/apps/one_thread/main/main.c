/* Tasks on the virtual clock share the process's main thread: while four tasks are alive the
 * process holds no thread for any of them, and each task keeps its own errno across the switches
 * between them (as each FreeRTOS task keeps its own with newlib's per-task reentrancy). */
#include <dirent.h>
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static int threads(void) {
    DIR *dir = opendir("/proc/self/task");
    if (!dir) return -1;
    int n = 0;
    for (struct dirent *e; (e = readdir(dir));)
        if (e->d_name[0] != '.') n++;
    closedir(dir);
    return n;
}

static void keeper(void *arg) {
    int mine = (int)(intptr_t)arg;
    errno = mine;
    vTaskDelay(1 + mine % 3); /* the others run and set theirs meanwhile */
    printf("%u %d keeps errno %d\n", (unsigned)xTaskGetTickCount(), mine, errno);
    vTaskDelay(20);
    vTaskDelete(NULL);
}

void app_main(void) {
    for (int i = 1; i <= 4; i++) xTaskCreate(keeper, "keeper", 4096, (void *)(intptr_t)(10 * i), 5, NULL);
    vTaskDelay(10);
    printf("%u threads %d\n", (unsigned)xTaskGetTickCount(), threads());
}
