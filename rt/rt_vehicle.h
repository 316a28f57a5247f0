/* rt_vehicle.h — the vehicle side of the HIL node: the vehicle and wheel
 * layer (model/dynamics.h) stepped with the pneumatic model in the cycle, the
 * node as the brake system of an XBR sender (J1939 PGN 1024, dbc/j1939_xbr.h,
 * EBS controller model/ebs.h) and as the plant of an ABS ECU (modulator
 * solenoids per wheel from CAN).  rt.h is the manual ("Vehicle, XBR, ABS");
 * this header is the state the node keeps for it (a plain struct inside
 * rt_node: no heap) and the hooks rt_node.c calls.
 */
#ifndef AIRBRAKE_RT_RT_VEHICLE_H
#define AIRBRAKE_RT_RT_VEHICLE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dynamics.h"
#include "ebs.h"

/* XBR System State (J1939-71 SPN 2917, EBC5 byte 2 bits 3-4). */
enum { RT_XBR_STATE_ANY = 0, RT_XBR_STATE_HIGHEST_ONLY = 1, RT_XBR_STATE_NONE = 2, RT_XBR_STATE_NA = 3 };
/* XBR Active Control Mode (SPN 2918, EBC5 byte 2 bits 5-8). */
enum {
    RT_XBR_ACTIVE_NONE = 0,     /* no brake demand being executed */
    RT_XBR_ACTIVE_DRIVER = 1,   /* the driver's demand, no external demand */
    RT_XBR_ACTIVE_ADDITION = 2, /* addition mode of XBR acceleration control */
    RT_XBR_ACTIVE_MAXIMUM = 3   /* maximum mode of XBR acceleration control */
};

/* Electro-pneumatic axle modulator of the EBS (see rt.h): a relay valve whose
 * control is an electrical pilot pressure.  Typical values, not measured:
 * the seat areas of the ABS modulator defaults (dynamics.h), the FBV's
 * proportional band (fbv.band of the vehicle files), a pilot lag of a
 * proportional solenoid. */
#define RT_EBS_INLET_AREA_M2 40e-6
#define RT_EBS_EXHAUST_AREA_M2 60e-6
#define RT_EBS_CD 0.7
#define RT_EBS_BAND_PA 0.3e5
#define RT_EBS_PILOT_TAU_S 0.02

typedef struct rt_vehicle {
    bool on; /* the vehicle layer is stepped (cfg.dyn with present) */
    ab_dyn dyn;
    double a_filt; /* deceleration the EBS loop measures (the layer's a) */
    /* XBR (rt_node.src index of the message that carries xbr_demand_m_s2, -1 none) */
    int xbr_src;
    bool xbr_active;       /* an external demand is being executed now */
    uint64_t xbr_releases; /* XBR control released (timeout, disqualified, mode 0) */
    unsigned xbr_mode;     /* XBR_MODE_* of the frame in use */
    unsigned active_mode;  /* RT_XBR_ACTIVE_* now */
    unsigned system_state; /* RT_XBR_STATE_* now */
    double xbr_demand;     /* m/s^2, of the frame in use (0 when not active) */
    double target;         /* the EBS loop's target deceleration, m/s^2 (+ = braking) */
    ab_ebs_params ep;
    ab_ebs ebs;
    double p_pilot[2]; /* gauge, Pa: the modulators' electrical pilot (lagged demand) */
    double p_mod[2];   /* gauge, Pa: the modulators' delivery (axle chambers) */
    double p_axle[2];  /* gauge, Pa: what the axle's brakes see (max of the pneumatic and the EBS) */
    /* the modulators' air (rt.h): drawn from the axle's supply tank (the core takes it out over
     * the next model step: ab_input.w_draw_kg_s), vented by their exhausts; kg since init */
    double m_draw_pending_kg[2];               /* drawn in the last step, not yet out of the tank */
    double m_drawn_kg, m_tank_kg, m_vented_kg; /* drawn; taken out of the tanks; vented */
    /* the ABS wheel modulators' air out of the tanks (ab_dyn_modulator_draw; dynamics.h), kg
     * since init, also in m_draw_pending_kg and m_tank_kg */
    double m_abs_drawn_kg;
    /* ABS: rt_node.src index per wheel command, -1 unbound */
    int abs_src[AB_N_WHEELS];
    unsigned sol[AB_N_WHEELS]; /* AB_MOD_* commanded now */
    bool abs_active;
} rt_vehicle;

struct rt_node;
struct can_frame;

/* rt_node_init, after the map is bound: the layer, the XBR and ABS sources.
 * 0, or -1 with a message. */
int rt_vehicle_init(struct rt_node *n, char *err, size_t errlen);
/* The cycle, after the input was chosen: XBR state and the solenoids. */
void rt_vehicle_input(struct rt_node *n, int64_t k);
/* The cycle, before each model step of dt_s: the modulators' pending draw
 * into the model's input (ab_input.w_draw_kg_s), so the tanks lose it over dt_s. */
void rt_vehicle_draw(struct rt_node *n, double dt_s);
/* The cycle, after each model step of dt_s. */
void rt_vehicle_step(struct rt_node *n, double dt_s);
/* The output quantities of the layer into qv[RT_OUT_COUNT] (others untouched). */
void rt_vehicle_outputs(const struct rt_node *n, double *qv);
/* A message's checksum by its protocol: J1939-71's 4-bit checksum for XBR
 * (PGN 1024), else -1 (the caller's byte sum applies). */
long rt_vehicle_checksum(const struct rt_node *n, uint32_t id, bool ext, const uint8_t *data, size_t len);
/* A source is a pedal source (binds a pedal quantity). */
bool rt_vehicle_is_pedal_source(const struct rt_node *n, int src);

#endif
