/* driver/rmt_types.h for the host build: the ESP32's RMT clock sources (soc/clk_tree_defs.h), the
 * types led_strip's RMT backend configuration names. The RMT driver itself is not modelled. */
#pragma once

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    RMT_CLK_SRC_APB = 4,      /* SOC_MOD_CLK_APB */
    RMT_CLK_SRC_REF_TICK = 11, /* SOC_MOD_CLK_REF_TICK */
    RMT_CLK_SRC_DEFAULT = 4,  /* APB */
} soc_periph_rmt_clk_src_t;
typedef soc_periph_rmt_clk_src_t rmt_clock_source_t;

#ifdef __cplusplus
}
#endif
