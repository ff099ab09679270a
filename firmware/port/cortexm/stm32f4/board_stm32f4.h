/* STM32F407 board layer of the satmd Cortex-M4F port (see board_stm32f4.c). */
#ifndef SATMD_BOARD_STM32F4_H
#define SATMD_BOARD_STM32F4_H

#include <stdbool.h>
#include <stdint.h>

#define BOARD_HSE_MHZ 8u     /* crystal (STM32F4-Discovery class boards) */
#define BOARD_SYSCLK_HZ 168000000u
#define BOARD_ADC_FULL_SCALE 4095u
#define BOARD_DAC_FULL_SCALE 4095u

/* 168 MHz from the crystal; from the HSI if the crystal does not start.
 * false: not running from the crystal-locked PLL. */
bool board_clock_init(void);
void board_analog_init(void);
void board_dac_write(uint32_t code);
void board_timers_init(uint32_t period_us);
uint32_t board_time_us32(void);

/* CAN1 at 1 Mbit/s, hardware filter passing accept_id only. false: the
 * controller did not leave initialisation mode (no bus / no transceiver). */
bool board_can_init(uint32_t accept_id);
/* Queue a frame in a free mailbox; false (nothing queued) if all are busy. */
bool board_can_send(uint32_t id, const uint8_t data[8], uint8_t dlc);
/* Take one frame from FIFO 0; false if empty. *overrun: frames were lost
 * to a full FIFO since the last call. */
bool board_can_receive(uint32_t *id, uint8_t data[8], uint8_t *dlc, bool *overrun);

bool board_watchdog_start(uint32_t timeout_ms);
void board_watchdog_feed(void);
bool board_reset_was_watchdog(void);

#endif /* SATMD_BOARD_STM32F4_H */
