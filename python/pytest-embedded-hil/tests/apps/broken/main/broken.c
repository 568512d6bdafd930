/* Does not compile: an undeclared identifier, the error pytest must show. */
#include <stdio.h>

void app_main(void) {
    printf("%d\n", undeclared_counter);
}
