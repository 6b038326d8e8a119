/* Shared between the CAN packer and decoder; not a public interface. */
#ifndef MPCAL_FORMATS_CAN_INTERNAL_H
#define MPCAL_FORMATS_CAN_INTERNAL_H

#include <stdbool.h>
#include <stdint.h>

#define MPCAL_CAN_WIRE_MAX 32767
#define MPCAL_CAN_WIRE_NA  (-32767 - 1) /* int16 "not available" */
#define MPCAL_CAN_RAW_NA   0xFFFFu      /* raw word "not available" (FD frame) */
/* Temperature on the wire: 0.01 degC absolute = 2500 + raw * 14.53 (the data
 * sheet's 0.1453 degC/LSB, 0 LSB = 25 degC). */
#define MPCAL_CAN_TEMP_CENTI_AT_ZERO      2500
#define MPCAL_CAN_TEMP_CENTI_PER_LSB_X100 1453

int16_t mpcal_can_to_wire(int32_t v, int32_t units_per_bit, bool *sat);
int16_t mpcal_can_temp_to_wire(uint16_t raw_word);
uint16_t mpcal_can_temp_from_wire(int16_t w);

#endif
