/* j1939_xbr.h — J1939 XBR (External Brake Request, PGN 1024 = 0x0400) as
 * pure functions: decode, encode, the message checksum, and the identifier.
 * No physics, no transport: a frame's 8 bytes and 29-bit identifier in,
 * fields out (and back).
 *
 * Layout (J1939-71; the same positions as the J1939 database Debian's
 * python3-canmatrix ships, which test_j1939_xbr decodes our frames with):
 *   bytes 1-2  SPN 2920 external acceleration demand, 1/2048 m/s^2 per bit,
 *              offset -15.687 m/s^2 (raw 0xFB00 .. 0xFFFF: not valid / n.a.)
 *   byte 3     bits 1-2 EBI mode, 3-4 priority, 5-6 control mode (2 bits each)
 *   byte 4     urgency, 0.4 % per bit (0 .. 100 %; above 250: not available)
 *   byte 8     bits 1-4 message counter, bits 5-8 message checksum
 * Checksum (J1939-71, as the public XBR/TSC1 senders compute it, e.g. Bill
 * Hass's J1939 fuzzer and the brupervisor j1939_checksum.c):
 *   s = byte1 + ... + byte7 + counter + the four bytes of the identifier
 *   checksum = ((s >> 4) + s) & 0x0F
 */
#ifndef AIRBRAKE_J1939_XBR_H
#define AIRBRAKE_J1939_XBR_H

#include <stdint.h>

#define XBR_PGN 0x0400u
#define XBR_BRAKES_ADDRESS 0x0Bu          /* J1939 preferred address: brakes - system controller */
#define XBR_DEMAND_RES (1.0 / 2048.0)     /* m/s^2 per bit */
#define XBR_DEMAND_OFFSET (-15.687)       /* m/s^2 */
#define XBR_DEMAND_RAW_MAX 0xFAFFu        /* highest valid raw demand */
#define XBR_URGENCY_RES 0.4               /* % per bit */

/* EBI mode (byte 3 bits 1-2, SPN 2914: endurance brake integration). */
enum { XBR_EBI_NONE = 0, XBR_EBI_ENDURANCE_ONLY = 1, XBR_EBI_ALLOWED = 2, XBR_EBI_NA = 3 };
/* Control mode (byte 3 bits 5-6). */
enum { XBR_MODE_OVERRIDE_DISABLED = 0, XBR_MODE_ADDITION = 1, XBR_MODE_MAXIMUM = 2, XBR_MODE_NA = 3 };

typedef struct xbr_msg {
    double demand_m_s2;       /* external acceleration demand (negative = braking) */
    unsigned ebi_mode;        /* 0..3 */
    unsigned priority;        /* 0..3 */
    unsigned control_mode;    /* XBR_MODE_* */
    double urgency_pct;       /* 0..100 */
    unsigned counter;         /* 0..15 */
    unsigned checksum;        /* 0..15, as received (decode) */
} xbr_msg;

typedef enum xbr_status {
    XBR_OK = 0,
    XBR_BAD_LENGTH,           /* fewer than 8 bytes */
    XBR_BAD_PGN,              /* identifier is not PGN 1024 */
    XBR_BAD_CHECKSUM,         /* byte 8's checksum does not match */
    XBR_DEMAND_NA,            /* raw demand above XBR_DEMAND_RAW_MAX (error / not available) */
    XBR_URGENCY_NA,           /* raw urgency above 250 */
    XBR_OUT_OF_RANGE,         /* encode: a field outside its range */
} xbr_status;

const char *xbr_status_text(xbr_status s);

/* 29-bit identifier: priority (0..7), PGN 1024 to destination da from source sa. */
uint32_t xbr_id(unsigned priority, unsigned da, unsigned sa);
/* The checksum of a frame (bytes 1-7, counter = low nibble of byte 8, id). */
unsigned xbr_checksum(const uint8_t data[8], uint32_t id29);

/* Decodes; fills *m even when the status is not XBR_OK (the fields as read;
 * all zero for XBR_BAD_LENGTH). */
xbr_status xbr_decode(uint32_t id29, const uint8_t *data, unsigned len, xbr_msg *m);
/* Encodes m (its checksum field is ignored: computed here); unused bytes 5-7 are 0xFF. */
xbr_status xbr_encode(const xbr_msg *m, uint32_t id29, uint8_t data[8]);

#endif
