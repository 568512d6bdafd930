const char *esp32_only(void);
const char *part_alpha(void);
const char *part_beta(void);
