/* An app whose start-up prints before app_main (a constructor that logs): its output belongs to
 * every run, so it is no fork server's. */
#include <stdio.h>

__attribute__((constructor)) static void greet_early(void) { printf("constructor says hello\n"); }

void app_main(void) { printf("app_main\n"); }
