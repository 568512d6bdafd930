/* A console REPL as ESP-IDF's console examples write it: commands with argtable3 arguments on the
 * UART REPL, the prompt named after the target ("esp32> "). */
#include <stdio.h>
#include "argtable3/argtable3.h"
#include "driver/gpio.h"
#include "esp_console.h"
#include "esp_log.h"

static const char *TAG = "repl";

static struct {
    struct arg_int *numbers;
    struct arg_end *end;
} sum_args;

static int sum(int argc, char **argv) {
    if (arg_parse(argc, argv, (void **)&sum_args) != 0) {
        arg_print_errors(stdout, sum_args.end, argv[0]);
        return 1;
    }
    int total = 0;
    for (int i = 0; i < sum_args.numbers->count; i++) total += sum_args.numbers->ival[i];
    printf("sum %d\n", total);
    return 0;
}

static struct {
    struct arg_int *level;
    struct arg_end *end;
} led_args;

static int led(int argc, char **argv) {
    if (arg_parse(argc, argv, (void **)&led_args) != 0) {
        arg_print_errors(stdout, led_args.end, argv[0]);
        return 1;
    }
    gpio_set_direction(GPIO_NUM_2, GPIO_MODE_INPUT_OUTPUT);
    gpio_set_level(GPIO_NUM_2, led_args.level->ival[0]);
    printf("GPIO2 level %d\n", gpio_get_level(GPIO_NUM_2));
    return 0;
}

void app_main(void) {
    esp_console_repl_t *repl = NULL;
    esp_console_repl_config_t repl_config = ESP_CONSOLE_REPL_CONFIG_DEFAULT();
    repl_config.prompt = CONFIG_IDF_TARGET ">";
    esp_console_dev_uart_config_t hw_config = ESP_CONSOLE_DEV_UART_CONFIG_DEFAULT();
    ESP_ERROR_CHECK(esp_console_new_repl_uart(&hw_config, &repl_config, &repl));

    sum_args.numbers = arg_intn(NULL, NULL, "<n>", 1, 10, "numbers to add");
    sum_args.end = arg_end(2);
    const esp_console_cmd_t sum_cmd = {.command = "sum", .help = "Add numbers", .func = sum, .argtable = &sum_args};
    ESP_ERROR_CHECK(esp_console_cmd_register(&sum_cmd));
    led_args.level = arg_int1(NULL, NULL, "<0|1>", "level");
    led_args.end = arg_end(1);
    const esp_console_cmd_t led_cmd = {.command = "led", .help = "Set GPIO2", .func = led, .argtable = &led_args};
    ESP_ERROR_CHECK(esp_console_cmd_register(&led_cmd));

    ESP_LOGI(TAG, "commands registered");
    ESP_ERROR_CHECK(esp_console_start_repl(repl));
}
