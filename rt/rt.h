/* rt.h — the real-time HIL node: the manual of the rt layer.
 *
 * rt/ joins the three other layers and is the only one that does: it reads
 * the pedal from CAN frames (can/), decodes it through a DBC and a map file
 * (dbc/), steps the brake model (model/) and sends the pressures back as
 * frames. The physics knows nothing of sockets, the CAN layer nothing of the
 * physics.
 *
 * ---- One cycle: rt_node_cycle(node, transport, now_ns, wall_ns) ------------
 *
 * The whole behaviour of the node is this one function. The real-time loop
 * (rt_start) calls it on CLOCK_MONOTONIC; replay (rt_replay) calls it on a
 * virtual clock taken from a log's timestamps. Each call:
 *
 *   1. ticks: k = floor((now_ns - t0_ns) / period). Normally k is one more
 *      than at the last call. When it is more than one more, the cycle is
 *      late: one overrun is counted, the missed periods (k - k_last - 1) are
 *      added to `missed_ticks` (Status_OverrunCount counts them, as the DBC
 *      says: "steps that missed their deadline"), Status_LateCycle is
 *      latched until the next status frame, and the missed time is handled
 *      by cfg.catchup:
 *        RT_CATCHUP_STEP (default): the model is stepped for all the time
 *          that passed, at most cfg.max_catchup_us (default 100 ms, option
 *          up to RT_MAX_CATCHUP_US = 1 s, in steps of at most AB_MAX_DT_S);
 *          the time stepped for missed periods is added to caught_up_us,
 *          time beyond the cap to dropped_model_us;
 *        RT_CATCHUP_SKIP: the model steps one period; all missed time is
 *          dropped (dropped_model_us).
 *      Without dropped time, model time tracks the clock: after the cycle of
 *      tick k the model has been stepped to (k + 1) periods after t0.
 *      Watchdog (cfg.watchdog_periods = N > 0): a cycle that missed N or
 *      more periods trips it (watchdog_trips, Status_Watchdog latched): the
 *      next frame of every output message carries J1939's "error" value in
 *      each model signal (raw 0xFE for 8 bits, 0xFExx for 16 bits, all ones
 *      but the last bit below 8 bits; J1939-71 5.1.4) instead of a value
 *      computed from stale inputs. The loop cannot send during a stall
 *      (SIGSTOP stops every thread), so this is the first thing the bus
 *      sees after one.
 *   2. input: every pending frame (can_transport_recv_batch, non-blocking,
 *      at most RT_RX_BATCH frames per call and RT_RX_CALLS calls) is decoded.
 *      Input messages are those with a signal bound in [inputs] of the map;
 *      each goes through the input monitor (below). Unknown IDs are counted
 *      (rx_unknown_id), known IDs that are neither input nor output in
 *      rx_ignored. A frame with the ID of one of the node's own output
 *      messages is an impostor (rx_impostor, Status_InputErrors bit 5):
 *      SocketCAN does not loop our own frames back to our socket
 *      (CAN_RAW_RECV_OWN_MSGS off), and replay skips " T" frames, so such a
 *      frame was sent by someone else.
 *
 *      Input monitor (per input message, as the brake ECU's own input
 *      checks; each kind counted in the stats and latched in
 *      Status_InputErrors until the next status frame):
 *        DLC       frame length != the DBC's DLC, or a bound signal missing:
 *                  rejected (rx_dlc_errors, bit 2);
 *        checksum  signal "...Checksum": sum of every other byte modulo 256
 *                  (airbrake.dbc: "Sum of bytes 0..6 modulo 256"); a
 *                  mismatch is rejected (rx_checksum_errors, bit 1);
 *        range     a bound signal outside its [min|max] (also J1939's error
 *                  0xFE / not-available 0xFF of EBC1's SPN 521): rejected
 *                  (rx_range_errors, bit 3);
 *        counter   signal "...Counter", step d = (value - last) mod 2^bits:
 *                  d = 0 is a repeated frame (rx_counter_repeated; a third
 *                  and further frame with the same value rx_counter_stuck):
 *                  rejected; d > cfg.counter_max_delta (default 1: every
 *                  frame +1, as airbrake.dbc says) is a skip
 *                  (rx_counter_skipped): the data is fresh, the frame is
 *                  used, but it is a bad frame (bit 0 for all three);
 *        rate      a frame sooner than cfg.rate_min_pct (e.g. 50 %) of
 *                  the message's GenMsgCycleTime after the previous one
 *                  that passed the checks above (receive timestamps; a
 *                  corrupted frame beside a good one is not a second
 *                  sender): used, but a bad frame. Off by default: a
 *                  sender that catches up after a delay (canplayer on the
 *                  emulated bench: 218 rate errors and 28 disqualifications
 *                  in a 4.5 s application) sends bursts of good frames;
 *                  (rx_rate_errors, bit 4).
 *      Fail-safe by the monitor: cfg.bad_frames_failsafe (default 3)
 *      consecutive bad frames of a source disqualify it (Status_InputInvalid,
 *      input_invalid_episodes); the next good frame qualifies it again. A
 *      disqualified source is treated like a timed-out one in 3.
  *   3. pedal: the input messages are sources in map-file order (airbrake.map:
 *      HIL_PedalCmd, then EBC1). The first source that is not timed out
 *      drives the model. A source times out when no valid frame of it was
 *      accepted for input_timeout_us (default: three of its
 *      GenMsgCycleTime; 100 ms when it has none). With every source timed
 *      out or disqualified (also at start, before the first frame) the
 *      pedal goes to the fail-safe: RT_FAILSAFE_RELEASE (pedal 0, force 0)
 *      or RT_FAILSAFE_HOLD (last accepted value); Status_FailSafe is latched
 *      until a status frame carried it (so every episode, however short, is
 *      in at least one status frame), Status_InputTimeout says whether
 *      every source timed out. The first valid frame ends the timeout.
 *      Which quantity drives the foot brake valve: cfg.pedal_source
 *      (AB_PEDAL_TRAVEL: pedal_travel_pct / 100; AB_PEDAL_FORCE:
 *      pedal_force_n); a source that has only the other one uses that.
 *   3b. faults: the events of cfg.scenario due at this model time (see
 *      "Fault scenario") are applied, ramps moved on (rt_fault.c).
 *   4. step: ab_model_step(model, input, n * period) (see 1).
 *   5. output: every output message (a signal bound in [outputs], plus the
 *      status message) whose cycle time (GenMsgCycleTime) is due is encoded
 *      from ab_model_output and sent, at most once per cycle: a late cycle
 *      sends each due message once with fresh values, never a burst of stale
 *      ones. A send the transport refuses as busy is retried next cycle (with
 *      fresh values) and counted in tx_busy; send errors count tx_errors.
 *      Messages without a cycle time are not sent (a warning at init).
 *   6. account: compute time (the caller passes the clock), frames, errors.
 *
 * No heap, no lock, no blocking call and bounded work inside the cycle: the
 * codec is bounded (dbc.h), the transport never blocks (transport.h), the
 * model step is bounded (model.h). tests/rt/test_rt_noheap.c proves zero
 * allocations while frames flow.
 *
 * ---- Vehicle, XBR, ABS (rt_vehicle.c) ---------------------------------------
 *
 * With cfg.dyn (the vehicle file's dynamics, model/dynamics.h) the vehicle
 * layer is stepped after every model step, from cfg.speed_m_s (--speed;
 * 0 = standing). Its outputs are map quantities (v_m_s, a_m_s2, s_m,
 * v_wheel_*_m_s, slip_*, slip_max, n_front_n, n_rear_n, and the EBC2
 * quantities v_front_axle_m_s, v_rel_*_m_s); 0 without the layer.
 *   XBR: the input message that binds xbr_demand_m_s2 and xbr_control_mode
 * (dbc/airbrake_ecu.dbc: J1939 XBR, PGN 1024 to 0x0B) is not a pedal source:
 * it goes through the same input monitor (DLC, range, counter, checksum:
 * for PGN 1024 J1939-71's 4-bit checksum, dbc/j1939_xbr.h, instead of the
 * byte sum; bad_frames_failsafe bad frames disqualify the sender), and times
 * out after cfg.xbr_timeout_us (--xbr-timeout-ms; default three of its
 * cycle times). While it is fresh, qualified and in addition (1) or maximum
 * (2) mode, the EBS loop (model/ebs.h: feed-forward + integrator on the
 * layer's deceleration) sets the pilot of one electro-pneumatic modulator
 * per axle (a relay valve: seats open in proportion to the error, orifice
 * flow from the circuit's tank, exhaust to atmosphere, the axle's chambers
 * as its volume; rt_vehicle.h for the values). The axle's brakes see the
 * larger of the pneumatic (pedal) and the modulator pressure; the target
 * deceleration is the XBR demand plus (addition) or the larger of it and
 * (maximum) the driver's, estimated from the pneumatic pressure through the
 * feed-forward. The modulators' air comes out of the axle's supply tank: what
 * a modulator's node gains over a step is drawn (rt_vehicle_draw puts it in
 * ab_input.w_draw_kg_s, the tank loses it over the next model step, counted
 * in m_exhausted_kg), what it loses is vented; rt_vehicle's m_drawn_kg,
 * m_tank_kg and m_vented_kg keep the account (test_xbr_air). The ABS wheel
 * modulators (dynamics.h "Modulator") draw theirs too: after each layer step
 * ab_dyn_modulator_draw gives what their inlets passed beyond what the
 * upstream's accounts took for the chambers (the core's chambers and these
 * EBS nodes), into the same pending draw (m_abs_drawn_kg; test_abs_air).
 * Otherwise (timeout, disqualified, mode 0 or 3, or EBI mode 1 "only
 * endurance brakes allowed", SPN 2914: this brake system has no endurance
 * brake, so it does not take control; EBI 0 and 2 use the foundation brakes,
 * all it has; test_xbr_ebi_mode) XBR control is released
 * at once. Feedback quantities: xbr_system_state (EBC5 SPN 2917: 0, or 2
 * while the sender is disqualified), xbr_active_mode (SPN 2918: 0 none,
 * 1 driver, 2 addition, 3 maximum), xbr_accel_limit_m_s2 (-mu_peak g),
 * brake_control_sa (EBC1 SPN 1481: the XBR sender's SA, 255 none),
 * abs_active, ebs_brake_switch, brake_pedal_pct.
 *   ABS plant: the messages binding abs_cmd_fl .. abs_cmd_rr (bit 0 hold,
 * bit 1 exhaust) drive the wheel modulators of the layer (dynamics.h); a
 * command source timed out or disqualified leaves its solenoids off (apply).
 *   dbc/airbrake_ecu.dbc + .map bind all of it (the node as the brakes, SA
 * 0x0B); the default database has no room in its bus-load budget for it.
 *
 * ---- Status message ----------------------------------------------------------
 *
 * cfg.status_msg (default "HIL_Status") is filled by the node, its signals
 * found by the end of their names: ModelRunning (1 while stepping),
 * ModelFault (1 after ab_model_step failed; the model is not stepped again),
 * InputTimeout, PedalSource (0 none, 1 + index of the source in use),
 * FaultsActive (scenario and command faults on now), FaultSwitched,
 * FailSafe, InputInvalid, InputErrors, LateCycle, Watchdog (latched since
 * the previous status frame, see 1. to 3.), OverrunCount (missed periods,
 * saturating),
 * StepTimeMax (longest compute time in us since
 * the last status frame), AliveCounter (+1 per status frame, wraps at the
 * signal's range), Checksum (sum of the other bytes modulo 256). A missing
 * signal is simply not written; a DBC without the message has no status.
 *
 * ---- The real-time loop (rt_start / rt_stop / rt_join) ------------------------
 *
 * rt_start() creates the cycle thread: SCHED_FIFO at cfg.prio (0: keep the
 * normal policy), optional CPU affinity (cfg.cpu >= 0), mlockall(MCL_CURRENT
 * | MCL_FUTURE), a pre-faulted stack; each cycle sleeps to an absolute
 * deadline with clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), measures
 * the wake-up latency (now - deadline) and calls rt_node_cycle. Without the
 * privilege for SCHED_FIFO or mlockall it warns once on stderr (before the
 * first cycle) and runs anyway; rt_stats.sched_fifo / .mem_locked say what
 * it got. After a late cycle the next deadline is the first tick after now.
 * The loop ends within one period of rt_stop() (async-signal-safe, it only
 * sets an atomic flag) or after cfg.duration_us.
 *
 * Recording (cfg.record != NULL): every frame received (error frames and
 * CAN FD frames included: the transport hands FD frames to the node before
 * rejecting them, can_sock_set_fd_sink) and sent is pushed by the cycle into
 * a lock-free single-producer single-consumer ring of RT_RECORD_RING
 * entries; a writer thread drains it into a candump log (canlog.h; direction
 * suffix " R" received / " T" sent). The cycle never waits for the writer:
 * if the ring is full the frame is counted in record_dropped (16 k entries
 * are ~20 s of the default traffic). record_pushed == record_written +
 * record_dropped at the end.
 *   Crash safety: the writer formats whole lines into a buffer and hands it
 * to the kernel with write(2) (no stdio) when it is full or
 * cfg.record_flush_ms (default 20 ms) after the first line in it, and polls
 * the ring every 2 ms. A write of whole lines leaves whole lines in the
 * file whenever the process dies (the page cache belongs to the kernel), so
 * after kill -9 every line is readable (dbc decode, replay) and at most the
 * frames of the last record_flush_ms + 2 ms are missing
 * (tests/rt/test_rt_record.c kills a child with SIGKILL and checks both).
 * A power loss may lose what the kernel had not written to the disk.
 *
 * Statistics (rt_stats): wake-up latency and compute time histograms (1 us
 * bins up to RT_HIST_US, then one overflow bin; exact maxima), overruns,
 * frames in/out, decode errors by kind, error frames, send failures,
 * input-to-output latency (from a pedal frame's receive timestamp to the
 * send of the first output frame computed after it). rt_stats_snapshot()
 * gets a consistent copy from another thread while the loop runs.
 *
 * ---- Replay (rt_replay) --------------------------------------------------------
 *
 * Reads a candump log of inputs, runs rt_node_cycle on a virtual clock (t0 =
 * the first frame's timestamp, one tick per period, a frame is delivered at
 * the first tick at or after its timestamp; frames marked " T" are skipped)
 * as fast as possible, and writes every frame the node sends as a candump
 * log stamped with the virtual time of its cycle. Same input, same output,
 * byte for byte. On the virtual clock there is no wake-up latency and no
 * compute time: Status_StepTimeMax and Status_OverrunCount are 0 in replay.
 * A real-time run and the replay of its record agree within one period of
 * time skew: each input frame is seen at the same tick or one tick apart
 * (tests/rt/test_rt_loop.c measures it).
 *
 * ---- Latency from pedal to pressures ----------------------------------------
 *
 * A pedal frame is used by the next cycle (at most one period plus the
 * wake-up latency after its arrival). A cyclic message carries the result
 * when it is next due (up to its cycle time later: 5 ms for HIL_Pressures1);
 * a send-on-change message carries it in that same cycle.
 *
 * ---- Send on change ------------------------------------------------------------
 *
 * A cyclic output message whose DBC gives it a token bucket (HilSpontBurst
 * frames, refilled at HilSpontRate frames/s; dbc.h) and signals with a
 * HilOnChangeDelta > 0 is also sent between its cycles: in the cycle in
 * which one of those signals, computed from the model's output (the
 * measured-output effects included, before the frame faults of the rt
 * layer: those never change when frames are sent), moved by more than its
 * delta since the last frame of the message, if the last frame is at least
 * GenMsgDelayTime old (at least one period) and the bucket holds a whole
 * frame, which the frame takes.  The cyclic frames keep their phase and take
 * no token.  So a step of a controlled pressure is on the bus in the cycle
 * that computed it (one period + wake-up after the pedal frame), and the
 * message adds at most burst + rate frames in any second: dbc_bus_load
 * counts exactly that.  A change that finds the bucket empty waits for a
 * token or the next cyclic frame (stats tx_on_change_held), so between two
 * frames a signal is off by at most its delta unless the bucket ran dry.
 * Default DBC: HIL_Pressures1 (chambers, ports 21/22), 5 kPa, 10 frames,
 * 4 frames/s, 1 ms: a pedal step's first 10 ms go out every cycle, then
 * the 5 ms frames and a token every 250 ms; bus load 29.31 % at 250 kbit/s
 * (was 28.42 %; budget 30 %).  cfg.cyclic_only ignores the attributes.
 * The integer bucket (1e-6 frames) keeps replay byte-identical.
 */
#ifndef AIRBRAKE_RT_RT_H
#define AIRBRAKE_RT_RT_H

#include <pthread.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "canlog.h"
#include "dbc.h"
#include "dbc_map.h"
#include "effect.h"
#include "model.h"
#include "outputs.h"
#include "rt_vehicle.h"
#include "transport.h"

#define RT_DEFAULT_PERIOD_US 1000u
#define RT_DEFAULT_PRIO 80
#define RT_DEFAULT_MAX_CATCHUP_US 100000u  /* 100 ms: one ab_model_step of AB_MAX_DT_S */
#define RT_MAX_CATCHUP_US 1000000u         /* the option's bound: 10 model steps in one late cycle */
#define RT_MAX_TX_MSGS 32         /* output messages of a node */
#define RT_MAX_SOURCES 8          /* pedal input messages */
#define RT_MAX_SIGNALS 64         /* signals of one message */
#define RT_RX_BATCH 64            /* frames per receive call */
#define RT_RX_CALLS 4             /* receive calls per cycle (bounds the work) */
/* a cycle's received frames (inputs, then the counting socket's other IDs)
 * are recorded in kernel-timestamp order: staged, sorted, then pushed */
#define RT_RECORD_STAGE (RT_RX_BATCH * (RT_RX_CALLS + 1))
#define RT_HIST_US 20000u         /* histogram range, 1 us bins */
#define RT_RECORD_RING 16384u     /* record ring entries (power of two) */
#define RT_OC_MAX 8               /* signals of one message that trigger a send on change */

typedef enum rt_failsafe { RT_FAILSAFE_RELEASE = 0, RT_FAILSAFE_HOLD = 1 } rt_failsafe;
/* Catch-up policy of a late cycle (see 1. above). */
typedef enum rt_catchup {
    RT_CATCHUP_STEP = 0,  /* step the model over the missed time, up to max_catchup_us */
    RT_CATCHUP_SKIP = 1   /* step one period; the missed time is dropped */
} rt_catchup;

/* Model quantities the map file may name (dbc_map.h), with their SI units. */
enum {
    RT_IN_PEDAL_TRAVEL_PCT,
    RT_IN_PEDAL_FORCE_N,
    /* XBR and ABS (rt_vehicle.c; see "Vehicle, XBR, ABS") */
    RT_IN_XBR_DEMAND,
    RT_IN_XBR_MODE,
    RT_IN_XBR_EBI,
    RT_IN_XBR_PRIORITY,
    RT_IN_XBR_URGENCY,
    RT_IN_ABS_FL,
    RT_IN_ABS_FR,
    RT_IN_ABS_RL,
    RT_IN_ABS_RR,
    /* the runtime fault command (see "Fault command") */
    RT_IN_FAULT_ID,
    RT_IN_FAULT_TARGET,
    RT_IN_FAULT_ENABLE,
    RT_IN_FAULT_VALUE,
    RT_IN_FAULT_RAMP,
    RT_IN_FAULT_SIGNAL,
    RT_IN_COUNT
};
/* The outputs: every line of model/outputs.h (RT_OUT_P_22 = AB_OUT_P_22, ...),
 * then the vehicle layer's and the brake system's feedback (rt_vehicle.c). */
/* clang-format off */
enum {
#define RT_OUT_ENUM_(id, ...) RT_OUT_##id = AB_OUT_##id,
    AB_OUTPUTS(RT_OUT_ENUM_)
#undef RT_OUT_ENUM_
    RT_OUT_MODEL_COUNT = AB_OUT_COUNT,
    /* the vehicle layer and the brake system's feedback (rt_vehicle.c) */
    RT_OUT_V = RT_OUT_MODEL_COUNT,
    RT_OUT_A,
    RT_OUT_S,
    RT_OUT_N_FRONT,
    RT_OUT_N_REAR,
    RT_OUT_W_FL,
    RT_OUT_W_FR,
    RT_OUT_W_RL,
    RT_OUT_W_RR,
    RT_OUT_SLIP_FL,
    RT_OUT_SLIP_FR,
    RT_OUT_SLIP_RL,
    RT_OUT_SLIP_RR,
    RT_OUT_V_FRONT_AXLE,
    RT_OUT_REL_FL,
    RT_OUT_REL_FR,
    RT_OUT_REL_RL,
    RT_OUT_REL_RR,
    RT_OUT_ABS_ACTIVE,
    RT_OUT_EBS_SWITCH,
    RT_OUT_PEDAL_POS,
    RT_OUT_CTRL_SA,
    RT_OUT_XBR_STATE,
    RT_OUT_XBR_ACTIVE,
    RT_OUT_XBR_LIMIT,
    RT_OUT_SLIP_MAX,
    RT_OUT_COUNT
};
/* clang-format on */
extern const dbc_quantity rt_input_quantities[RT_IN_COUNT];
extern const dbc_quantity rt_output_quantities[RT_OUT_COUNT];

/* The default database and map (dbc/airbrake.dbc, dbc/airbrake.map), compiled
 * in so that the node works from any directory. */
extern const char rt_default_dbc_text[];
extern const char rt_default_map_text[];

/* ---- Fault scenario (--scenario FILE) ------------------------------------------
 *
 * A timed fault script, parsed once before the loop starts into a fixed table
 * (rt_scenario; no heap): rt_node_init resolves it, the cycle switches the
 * faults at their scheduled model time (tick ceil(t / period); the model has
 * been stepped to that tick when the fault takes effect) with no allocation.
 * Same input + same scenario = the same output, byte for byte (replay).
 *
 * One event per line; '#' starts a comment; blank lines are skipped:
 *   TIME ACTION
 *   TIME     NUMBER [s|ms] (a bare number is seconds; "1.5 s", "1.5s", "1500 ms");
 *            decimal only; times must not decrease from line to line
 *   ACTION   leak CIRCUIT area=AREA        chambers of the circuit leak (effect leak, 0 .. 2 mm2)
 *          | leak_tank CIRCUIT area=AREA   the circuit's supply tank leaks (leak_tank, 0 .. 5 mm2)
 *          | leak_control area=AREA        the relay control line leaks (leak_control, 0 .. 0.5 mm2)
 *          | leak_port PORT area=AREA      a valve's delivery port leaks (0 .. 2 mm2): PORT p22 (FBV
 *                                          port 22), p21 (FBV port 21), p2 (the relay's port 2);
 *                                          physical mode: the line's first node (the valve's
 *                                          delivery chamber), downstream of a restrict; thesis mode
 *                                          (no lines): the node the valve delivers into, i.e. the
 *                                          chambers (p22, p2; one orifice for the axle, not one per
 *                                          chamber) or the relay control node (p21 = leak_control).
 *                                          Effect leak_port (rt_fault.c, registered as burst; the
 *                                          valve hook: the leak's C_d A added to the exhaust seat's,
 *                                          whose flow goes to atmosphere from the port: exact, the
 *                                          orifice law is linear in C_d A; one instance, a parameter
 *                                          per port)
 *          | loss CIRCUIT                  loss of one circuit (R13 "failure of a part of the
 *                                          transmission"): a severed delivery line, effect
 *                                          `burst` (registered by rt/, rt_fault.c) at
 *                                          RT_LOSS_AREA_M2 per chamber (leak's range stops at 2 mm2;
 *                                          registered by the first rt_node_init that needs it:
 *                                          call it from main, before any loop thread)
 *          | restrict CIRCUIT open=FRACTION   blocked or restricted delivery line: the valve feeding
 *                                          the circuit's chambers (FBV port 22 front, relay rear)
 *                                          passes only FRACTION (0 .. 1, or 0 .. 100%) of the
 *                                          C_d A its law gives, inlet and exhaust (effect
 *                                          line_restrict, registered by rt/ as burst; the model's
 *                                          valve hook, after the stuck seats': the line is
 *                                          downstream; 1 = free, the neutral size; rampable)
 *          | block CIRCUIT                 restrict CIRCUIT open=0: the chambers keep the air
 *                                          shut in with them (and the line's, physical mode)
 *          | sensor CHANNEL offset=PRESSURE   reading + offset (effect sensor_offset, +-1.2 bar)
 *          | sensor CHANNEL gain=NUMBER       reading x gain (effect sensor_gain, 0.5 .. 2)
 *          | sensor CHANNEL stuck          every signal carrying the channel holds the value it
 *                                          had when the fault switched on (the model goes on)
 *          | sensor CHANNEL error|na       J1939 "error" / "not available" raw value (0xFE.. /
 *                                          0xFF..) in every signal carrying the channel
 *          | sensor CHANNEL noise=PRESSURE [seed=N]
 *                                          + Gaussian noise of that standard deviation, drawn
 *                                          per tick from a hash of (seed, fault, tick): the
 *                                          same in every replay, whatever the cycle timing
 *                                          (seed: decimal 0 .. 2^32-1, default 1)
 *          | sensor CHANNEL drift=PRESSURE/s  + rate x time since the fault switched on
 *                                          (integrated per tick, so a ramped rate is honest)
 *          | signal MSG.SIG offset=X | gain=X | noise=X [seed=N] | drift=X/s | stuck | error | na
 *                                          the same on one output signal only (any signal of
 *                                          the node's output messages, B and AIR1 too); X is a
 *                                          bare decimal in the DBC signal's unit ("kPa", "mm");
 *                                          applied to the physical value before encoding
 *          | freeze_counter MESSAGE        the message's rolling counter (a signal "...Counter"
 *                                          the node fills: Status_AliveCounter in the default
 *                                          DBC) keeps the value of the last frame sent
 *          | bad_checksum MESSAGE          its "...Checksum" signal is sent as the right
 *                                          value + 1 (mod 2^bits): always wrong
 *          | delay MESSAGE by=DURATION     every frame leaves DURATION (rounded up to periods)
 *                                          after it was computed, in order, through a delay
 *                                          line of RT_DELAY_FRAMES frames per message (at
 *                                          most RT_MAX_DELAYS delayed messages; init refuses a
 *                                          delay that would need more frames in flight); on
 *                                          clear, the frames still in the line are dropped
 *          | stuck_closed VALVE | stuck_open VALVE
 *                                          the valve's inlet (supply) seat held closed / fully
 *                                          open whatever its law says; the exhaust seat still
 *                                          works (a stuck-open inlet blows through it).  VALVE
 *                                          fbv_front (port 22 seat) | fbv_rear (port 21) | relay.
 *                                          Effects fbv_inlet_stuck / relay_inlet_stuck (rt_fault.c,
 *                                          the model's valve hook: full area C_d x inlet_area,
 *                                          thesis mode C_d x orifice_area)
 *          | compressor fail | compressor delivery=FRACTION
 *                                          the compressor delivers that fraction of its flow (0:
 *                                          failed; rampable); effect compressor_fail (the model's
 *                                          charge hook).  Init refuses it without a compressor
 *                                          (physical mode, compressor.enabled = 1)
 *          | drop MESSAGE                  the output message is not sent (dropout; the status
 *                                          message too: its latches then wait for its return)
 *          | ramp FAULT PARAM=A..B over DURATION
 *                                          FAULT one of leak CIRCUIT, leak_tank CIRCUIT,
 *                                          leak_control, leak_port PORT, restrict CIRCUIT (open), sensor CHANNEL (offset, gain, noise,
 *                                          drift), signal MSG.SIG (the same), compressor
 *                                          (delivery); linear from A to
 *                                          B (B's unit applies to a bare A), then holds B
 *          | clear FAULT                   FAULT as above without a value (sensor CHANNEL and
 *                                          signal MSG.SIG clear all of its faults) | clear all
 *   CIRCUIT  front | rear
 *   CHANNEL  front | rear | p22 | p21 | control | tank_front | tank_rear (ab_channel_names)
 * Order on one value: the model's reading (offset/gain effects), then drift,
 * noise (channel, SI), then the signal's offset, gain, drift, noise (DBC
 * unit), then stuck holds what that gave in the first frame after it
 * switched on (a channel: the cycle it switched on); error / na replace the
 * raw bits last.  A value the codec cannot carry saturates at the signal's
 * [min|max] (tx_saturated).
 * Errors name FILE:LINE:COLUMN, the token and what is valid.  Physical
 * faults are effect instances (model/effect.h) enabled at init at a neutral
 * size (area 0, offset 0, gain 1) and switched with ab_model_effect_set, so
 * the air account still closes; stuck / error / na / drop act on the frame
 * in the rt layer before sending (not effects: they are not a reading of
 * the model but of the bus).  An instance at its neutral size is idle
 * (ab_model_effect_idle: the model skips its hooks).  At most
 * RT_SCN_MAX_EVENTS events and RT_SCN_MAX_FAULTS distinct faults; together
 * with the vehicle's effects and the fault command's at most AB_MAX_EFFECTS
 * instances.  Status_FaultsActive says how many faults
 * are on, Status_FaultSwitched that one switched since the previous status
 * frame (so the record and replay's output show when); stats.fault_switches
 * counts the switches.  Not switchable at run time (their parameters are
 * read by the effects' setup at init): relay_opening, pipe_friction /
 * line_volume (a line's friction and volume; a blocked or restricted line
 * at run time is restrict / block).  The effects the rt layer registers
 * (burst, fbv_inlet_stuck, relay_inlet_stuck, compressor_fail,
 * line_restrict) are not fitting candidates: diagnose never sees them.
 */
/* ---- Fault command (HIL_FaultCmd -> HIL_FaultStatus) -----------------------------
 *
 * The input message that binds fault_id (dbc/airbrake.map: HIL_FaultCmd) is
 * not a pedal source: each of its frames is one command.  It goes through
 * the input monitor as the pedal does (DLC, checksum, range, rolling
 * counter: a repeated counter value is rejected, a skipped one counted and
 * the frame used; cfg.bad_frames_failsafe bad frames in a row disqualify the
 * sender, whose frames are then rejected until a good one qualifies it
 * again).  A frame that passes is applied in the cycle that read it, before
 * the model step, through the scenario's fault table (no heap):
 *   id (fault_id)   target (fault_target)      value (fault_value)
 *   0 clear all     -                          - (every fault off, scenario's too)
 *   1 loss          circuit 0 front, 1 rear    -   (effect burst, RT_LOSS_AREA_M2)
 *   2 leak          circuit                    mm2 (effect leak, its range)
 *   3 leak_tank     circuit                    mm2 (effect leak_tank, its range)
 *   4 compressor    0                          delivered fraction 0..1 (physical
 *                                              mode with a compressor only)
 *   5 stuck, 6 error, 7 na (sensor CHANNEL)    channel: ab_channel_names order
 *   8 noise         channel                    kPa standard deviation (>= 0; seed 1)
 *   9 drift         channel                    kPa/s
 *  10 stuck_closed  valve 0 fbv_front (port 22  -   (effect fbv_inlet_stuck / relay_inlet_stuck,
 *  11 stuck_open    seat), 1 fbv_rear (21),         the model's valve hook)
 *                   2 relay
 *  12 offset        channel                    kPa (effect sensor_offset: +-120 kPa)
 *  13 gain          channel                    factor (effect sensor_gain: 0.5 .. 2)
 *  14 leak_control  0                          mm2 (effect leak_control: the relay control line)
 *  15 restrict      circuit                    open fraction 0..1, 0 blocked (effect line_restrict)
 *  27 leak_port     port 0 p22, 1 p21, 2 p2    mm2 (effect leak_port: 0 .. 2; the scenario's leak_port)
 *  16 drop          output message k:          -   (the scenario's drop MESSAGE)
 *  17 freeze_counter  the node's k-th output   -   (freeze_counter MESSAGE: a "...Counter" it fills)
 *  18 bad_checksum    message in the DBC's     -   (bad_checksum MESSAGE: a "...Checksum" it fills)
 *  19 delay           order, from 0 (bound     ms  (delay MESSAGE by=: above 0, within the
 *                     outputs, the status and      RT_DELAY_FRAMES of a line; a delay line is
 *                     the acknowledgement;         taken when it switches on: at most
 *                     at most RT_CMD_TARGETS)      RT_MAX_DELAYS delayed messages at once, the
 *                                                  scenario's included; off, its frames in flight
 *                                                  are dropped)
 *                  (default DBC: 0 HIL_Pressures1, 1 HIL_Pressures2, 2 HIL_Strokes, 3 HIL_Status,
 *                  4 HIL_FaultStatus, 5 B, 6 AIR1; dropping HIL_FaultStatus silences the
 *                  acknowledgement until it is cleared, e.g. by id 0)
 *  20 stuck, 21 error, 22 na,  output message k   the scenario's signal MSG.SIG faults: value
 *  23 noise, 24 drift (/s),    as for 16-19;      in the signal's DBC unit (kPa, mm; noise
 *  25 offset, 26 gain          fault_signal       >= 0, seed 1); a fault on a signal a scenario
 *                              (FaultCmd_Signal): line names too switches that line's entry.
 *                              the signal's index in the message in the DBC's order (from 0;
 *                              one the model fills: not a counter, checksum or status signal);
 *                              the entry is taken from a pool of RT_CMD_SIG_SLOTS = 8 made at
 *                              init (given back when off: at most 8 on at once, else refused)
 * fault_enable 1 switches on (or changes the value), 0 off; fault_ramp_s > 0
 * ramps ids 2, 3, 4, 8, 9, 12, 13, 14, 15, 23-27 from their present value (neutral
 * when off) to the value.  These are the faults of the scenario grammar with the same
 * semantics: a command and a scenario line on the same fault switch the same
 * entry.  The physical ones need effect instances, made at init at neutral
 * size after the scenario's and the vehicle's (at most AB_MAX_EFFECTS = 32
 * in all, in the order of the table: loss front, loss rear, leak front, leak
 * rear, leak_tank front, leak_tank rear, compressor, the six seats, offset
 * and gain per channel, leak_control, then restrict front and rear, then
 * one leak_port for the three ports, last: 31 with a compressor); a command on a fault without
 * one is refused.  An instance at its neutral size is idle
 * (ab_model_effect_idle): the model skips its hooks, so the instances kept
 * for commands cost no cycle time until one switches on.  The message faults
 * (16-19) need no instance: their entries (one per kind and output message
 * that has what the kind acts on, RT_CMD_TARGETS messages at most) are made
 * at init once the messages are known (rt_fault_add_msg_commands), the
 * delay lines taken when a delay switches on.  Results: accepted, refused
 * (unknown id, target or value out of range, no instance; the reason in
 * RefuseReason), rejected (the input monitor); counted in stats.cmd_accepted
 * / cmd_refused / cmd_rejected.
 *   The acknowledgement is cfg.fault_status_msg (default "HIL_FaultStatus"):
 * sent at its GenMsgCycleTime and in the cycle that handled a command frame
 * (the next one a cycle time later); signals by the end of their names:
 * ActiveMask (bit id-1 while a fault of ids 1-15 is on; bit 15 a signal
 * fault: a scenario's signal MSG.SIG or ids 20-26), ActiveMaskHigh (bit id-16 for ids
 * 16-19), ActiveMaskTop (bit id-27 for id 27), ActiveCount, LastResult (0 none, 1 accepted, 2 refused, 3
 * rejected), RefuseReason (RT_CMD_WHY_*: why the last frame that passed the
 * monitor was refused, 0 if it was not), LastCmdSeq / LastId / LastTarget
 * (of the last frame that passed the monitor), RefusedCount (refused +
 * rejected, saturating), AliveCounter, Checksum.
 */
enum {
    RT_CMD_CLEAR_ALL,
    RT_CMD_LOSS,
    RT_CMD_LEAK,
    RT_CMD_LEAK_TANK,
    RT_CMD_COMPRESSOR,
    RT_CMD_STUCK,
    RT_CMD_ERROR,
    RT_CMD_NA,
    RT_CMD_NOISE,
    RT_CMD_DRIFT,
    RT_CMD_STUCK_CLOSED,
    RT_CMD_STUCK_OPEN,
    RT_CMD_OFFSET,
    RT_CMD_GAIN,
    RT_CMD_LEAK_CONTROL,
    RT_CMD_RESTRICT,
    RT_CMD_DROP,
    RT_CMD_FREEZE_COUNTER,
    RT_CMD_BAD_CHECKSUM,
    RT_CMD_DELAY,
    RT_CMD_SIG_STUCK, /* 20-26: one output signal (fault_signal), RT_CMD_SIG_SLOTS at once */
    RT_CMD_SIG_ERROR,
    RT_CMD_SIG_NA,
    RT_CMD_SIG_NOISE,
    RT_CMD_SIG_DRIFT,
    RT_CMD_SIG_OFFSET,
    RT_CMD_SIG_GAIN,
    RT_CMD_LEAK_PORT, /* 27: a valve's delivery port (RT_PORT_*) */
    RT_CMD_IDS
};
enum { RT_CMD_NONE, RT_CMD_ACCEPTED, RT_CMD_REFUSED, RT_CMD_REJECTED }; /* FaultStatus_LastResult */
enum {                         /* FaultStatus_RefuseReason: why the last frame that passed the monitor was refused */
       RT_CMD_WHY_NONE,        /* accepted (or nothing yet) */
       RT_CMD_WHY_ID,          /* unknown fault id */
       RT_CMD_WHY_TARGET,      /* no such circuit, channel, valve or output message */
       RT_CMD_WHY_VALUE,       /* value outside the fault's range (delay: more frames than its line holds) */
       RT_CMD_WHY_INSTANCE,    /* no effect instance for it (none left, or no compressor) */
       RT_CMD_WHY_NO_COUNTER,  /* freeze_counter: the message has no rolling counter the node fills */
       RT_CMD_WHY_NO_CHECKSUM, /* bad_checksum: the message has no checksum the node fills */
       RT_CMD_WHY_NOT_SENT,    /* delay: the message has no cycle time */
       RT_CMD_WHY_NO_LINE,     /* delay: RT_MAX_DELAYS messages are delayed already */
       RT_CMD_WHY_SIGNAL,      /* ids 20-26: no such signal in the message, or not one the model fills */
       RT_CMD_WHY_NO_SLOT,     /* ids 20-26: RT_CMD_SIG_SLOTS signal faults are on already */
};
#define RT_CMD_OTHER_BIT 15        /* FaultStatus_ActiveMask: a scenario fault of no command id */
#define RT_CMD_MSG_ID0 RT_CMD_DROP /* ids 16-19: FaultStatus_ActiveMaskHigh, bit id - RT_CMD_MSG_ID0 */
#define RT_CMD_SIG_ID0 RT_CMD_SIG_STUCK /* ids from here: a signal fault (FaultStatus_ActiveMask bit 15) */
#define RT_CMD_SIG_SLOTS 8              /* signal faults by command on at once (a fixed pool in the table) */
#define RT_CMD_TOP_ID0 RT_CMD_LEAK_PORT /* ids from here: FaultStatus_ActiveMaskTop, bit id - RT_CMD_TOP_ID0 */
#define RT_CMD_TARGETS 16          /* targets a command addresses (FaultCmd_Target: 4 bits) */
/* the faults a command can switch (the table above) */
#define RT_CMD_MAX_FAULTS (6 + 1 + 5 * 7 + 2 * 3 + 2 * 7 + 1 + 2 + 4 * RT_CMD_TARGETS + RT_CMD_SIG_SLOTS + 3)

#define RT_SCN_MAX_EVENTS 128
#define RT_LOSS_AREA_M2 23e-6 /* C_d A of a severed 8 x 1 mm line: 0.8 x 28 mm2 bore (rt_fault.c, burst) */
#define RT_SCN_MAX_FAULTS 32
#define RT_SCN_NAME 64

typedef enum rt_fault_kind {
    RT_FK_LEAK,
    RT_FK_LEAK_TANK,
    RT_FK_LEAK_CONTROL,
    RT_FK_LOSS,
    RT_FK_OFFSET,
    RT_FK_GAIN,
    RT_FK_NOISE,
    RT_FK_DRIFT,
    RT_FK_STUCK,
    RT_FK_ERROR,
    RT_FK_NA,
    RT_FK_DROP,
    RT_FK_FREEZE_COUNTER,
    RT_FK_BAD_CHECKSUM,
    RT_FK_DELAY,
    RT_FK_STUCK_CLOSED,
    RT_FK_STUCK_OPEN,
    RT_FK_COMPRESSOR,
    RT_FK_RESTRICT,
    RT_FK_LEAK_PORT,
    RT_FK_KINDS
} rt_fault_kind;

enum { RT_VALVE_FBV_FRONT, RT_VALVE_FBV_REAR, RT_VALVE_RELAY }; /* stuck_closed / stuck_open VALVE */
enum { RT_PORT_22, RT_PORT_21, RT_PORT_2 }; /* leak_port PORT: the valve feeding AB_NODE_FRONT, _CONTROL, _REAR */

#define RT_DELAY_FRAMES 256 /* frames in flight in one delay line */
#define RT_MAX_DELAYS 4     /* delayed messages at once (rt_node.delay) */

typedef struct rt_fault {
    rt_fault_kind kind;
    int where;             /* circuit (0 front, 1 rear), channel (AB_CH_*), valve (RT_VALVE_*), or -1 */
    bool on_signal;        /* signal MSG.SIG: msg and sig name it */
    char msg[RT_SCN_NAME]; /* drop, freeze_counter, bad_checksum, delay, signal: the message's name */
    char sig[RT_SCN_NAME]; /* signal: the signal's name */
    uint32_t seed;         /* noise */
    /* resolved by rt_node_init */
    int inst[2]; /* effect instances in the model, -1 none */
    int param;   /* the instance's parameter it sets (leak_port: the port's area), 0 for the others */
    int tx;      /* message faults and signal: index in rt_node.tx */
    int sig_index;    /* signal: index in the message */
    int q;            /* channel faults of the rt layer: RT_OUT_* quantity */
    int dline;        /* delay: index in rt_node.delay */
    double acc;       /* drift: the offset accumulated so far (SI, or the signal's unit) */
    int64_t acc_tick; /* drift: model tick acc is at */
    /* state (the cycle) */
    bool active;
    double value; /* SI, the effect parameter now */
    double ramp_a, ramp_b;
    int64_t ramp_t0, ramp_ticks; /* ramp: from tick ramp_t0 over ramp_ticks; 0 = no ramp */
    double held;                 /* stuck: the value frozen, SI */
    bool held_set;
    bool cmd;         /* added for the fault command (not in the scenario file) */
    bool slot;        /* cmd: one of the signal pool's (ids 20-26): kind, msg, sig set when taken, free when off */
    bool unavailable; /* cmd: no effect instance was left for it (commands refused) */
} rt_fault;

typedef enum rt_event_op { RT_EV_SET, RT_EV_RAMP, RT_EV_CLEAR, RT_EV_CLEAR_ALL } rt_event_op;

typedef struct rt_event {
    int64_t t_ns; /* from tick 0 */
    int64_t tick; /* resolved: ceil(t / period) */
    rt_event_op op;
    int fault;         /* index in rt_scenario.fault; -1 for clear all / clear sensor CHANNEL */
    int clear_channel; /* clear sensor CHANNEL: the channel, else -1 */
    bool clear_signal; /* clear signal MSG.SIG: every fault on the signal of `fault` */
    double a, b;       /* SET: a; RAMP: a..b */
    int64_t dur_ns;
    int line;
} rt_event;

typedef struct rt_scenario {
    char file[128];
    int n_events, n_faults;
    rt_event ev[RT_SCN_MAX_EVENTS];
    rt_fault fault[RT_SCN_MAX_FAULTS + RT_CMD_MAX_FAULTS]; /* the scenario's, then the command's */
    int next; /* the cycle: next event to apply */
} rt_scenario;

/* Parse a scenario from text (`name` is used in messages) or from a file
 * (a regular file of at most 1 MiB).  0, or -1 with "NAME:LINE:COL: ..." */
int rt_scenario_parse(const char *text, size_t len, const char *name, rt_scenario *s, char *err, size_t errlen);
int rt_scenario_load(const char *path, rt_scenario *s, char *err, size_t errlen);

typedef struct rt_config {
    uint32_t period_us;          /* cycle period [RT_DEFAULT_PERIOD_US] */
    int prio;                    /* SCHED_FIFO priority 1..99, 0 = normal policy [80] */
    int cpu;                     /* CPU for the cycle thread, -1 = any [-1] */
    uint64_t duration_us;        /* rt_start: stop after this long, 0 = until rt_stop [0] */
    uint32_t input_timeout_us;   /* 0 = three cycle times of each source [0] */
    rt_failsafe failsafe;        /* [RT_FAILSAFE_RELEASE] */
    ab_pedal_source pedal_source;/* [AB_PEDAL_TRAVEL] */
    rt_catchup catchup;          /* what a late cycle does with the missed time [RT_CATCHUP_STEP] */
    uint32_t max_catchup_us;     /* most model time a late cycle catches up [RT_DEFAULT_MAX_CATCHUP_US] */
    uint32_t watchdog_periods;   /* a cycle that missed this many periods marks the outputs invalid, 0 = off [0] */
    const char *status_msg;      /* status message name ["HIL_Status"]; "" = none */
    const char *fault_status_msg; /* fault command acknowledgement ["HIL_FaultStatus"]; "" = none */
    /* input monitor (see "Input monitor" above) */
    uint32_t counter_max_delta;  /* rolling counter steps accepted as good: 1 .. this [1] */
    uint32_t bad_frames_failsafe;/* consecutive bad frames that disqualify a source [3] */
    uint32_t rate_min_pct;       /* a frame sooner than this % of its cycle time is a rate error, 0 = off [0] */
    FILE *record;                /* candump log of every frame, NULL = none */
    const char *record_ifname;   /* interface name written in the record ["vcan0"] */
    uint32_t record_flush_ms;    /* the record writer write()s its whole lines at least this often [20] */
    const rt_scenario *scenario; /* timed faults (see "Fault scenario"), copied at init; NULL = none */
    /* vehicle, XBR, ABS (see "Vehicle, XBR, ABS") */
    const ab_dyn_params *dyn; /* the vehicle layer's parameters, NULL (or !present) = no vehicle layer */
    double speed_m_s;         /* initial vehicle speed [0: standing] */
    uint32_t xbr_timeout_us;  /* XBR input timeout, 0 = three of its cycle times [0] */
    bool cyclic_only;         /* ignore the DBC's send-on-change attributes: every message at its cycle only [false] */
} rt_config;

void rt_config_defaults(rt_config *c);

typedef struct rt_hist {
    uint32_t bin[RT_HIST_US + 1];  /* bin[i]: i us; bin[RT_HIST_US]: >= RT_HIST_US */
    uint64_t n;
    uint64_t max_ns;
    double sum_ns;
} rt_hist;

/* Value at quantile q (0..1) in us (upper edge of the bin), from the histogram. */
double rt_hist_quantile_us(const rt_hist *h, double q);

typedef struct rt_stats {
    uint64_t cycles;            /* calls of rt_node_cycle */
    uint64_t ticks;             /* periods of model time stepped */
    uint64_t overruns;          /* late cycles (more than one tick since the last) */
    uint64_t missed_ticks;      /* ticks without their own cycle */
    uint64_t dropped_model_us;  /* model time not stepped (beyond max_catchup_us, or RT_CATCHUP_SKIP) */
    uint64_t caught_up_us;      /* model time stepped for missed periods in late cycles */
    uint64_t late_max_us;       /* longest time missed by one late cycle (missed periods x period) */
    uint64_t watchdog_trips;    /* late cycles that marked the outputs invalid */
    uint64_t rx_frames;         /* frames handed to the node by the transport */
    uint64_t rx_accepted;       /* input frames used */
    uint64_t rx_unknown_id;     /* IDs not in the DBC */
    uint64_t rx_ignored;        /* known IDs that are not inputs (e.g. our outputs) */
    uint64_t rx_rtr;            /* RTR frames */
    uint64_t rx_err_frames;     /* error frames (transport's decode + delivered ones) */
    uint64_t rx_dlc_errors;     /* input frames too short for their signals */
    uint64_t rx_range_errors;   /* input values outside the signal's [min|max] */
    uint64_t rx_checksum_errors;
    uint64_t counter_errors;    /* rx_counter_repeated + rx_counter_stuck + rx_counter_skipped */
    uint64_t rx_counter_repeated; /* counter equal to the last one (frame rejected) */
    uint64_t rx_counter_stuck;  /* ... and equal to the one before it too (rejected) */
    uint64_t rx_counter_skipped;/* counter step > counter_max_delta (frame used) */
    uint64_t rx_rate_errors;    /* frame sooner than rate_min_pct of its cycle time (used) */
    uint64_t rx_impostor;       /* frames with an ID of our own outputs: another sender */
    uint64_t input_invalid_episodes; /* transitions of a source into disqualified */
    uint64_t rx_transport_errors; /* recv_batch returned -1 */
    uint64_t input_timeouts;    /* transitions into input timeout */
    uint64_t tx_frames;         /* frames the transport accepted */
    uint64_t tx_busy;           /* refused as busy: retried next cycle */
    uint64_t tx_errors;         /* send errors */
    uint64_t tx_saturated;      /* frames with a value clamped by the codec */
    uint64_t tx_on_change;      /* frames sent on change, between their cycles (see "Send on change") */
    uint64_t tx_on_change_held; /* cycles in which a change waited: no token left, or within the gap */
    uint64_t tp_dlc_rejected;   /* transport: classic frames with len > 8 dropped */
    uint64_t tp_fd_rejected;    /* transport: CAN FD frames dropped */
    uint64_t tp_bad_size;       /* transport: odd-sized datagrams */
    uint64_t tp_kernel_drops;   /* transport: kernel receive-queue drops */
    uint64_t mon_frames;        /* frames read from the monitor transport (rt_node_set_monitor) */
    uint64_t mon_kernel_drops;  /* its kernel receive-queue drops: frames of other IDs lost in a flood */
    uint64_t record_pushed, record_written, record_dropped;
    uint64_t fault_switches; /* scenario events and fault commands applied (switched on, off, ramps started) */
    uint64_t cmd_accepted, cmd_refused, cmd_rejected; /* fault command frames (see "Fault command") */
    bool sched_fifo, mem_locked, cpu_pinned;
    bool input_timeout;         /* now */
    bool input_invalid;         /* now: a source is disqualified by the input monitor */
    bool failsafe;              /* now: no usable source, the pedal is at its fail-safe value */
    bool model_fault;
    int pedal_source_index;     /* -1 none (timed out), else index of the source */
    rt_hist latency;            /* wake-up latency: now - deadline */
    rt_hist compute;            /* cycle compute time */
    rt_hist in_out;             /* pedal frame receive -> first output frame after it */
} rt_stats;

/* A tx message of the node, resolved at init. */
typedef struct rt_tx_msg {
    const dbc_message *msg;
    uint32_t cycle_ticks;        /* GenMsgCycleTime in periods (>= 1) */
    uint64_t next_due_tick;
    bool invalid_next;           /* watchdog: the next frame carries J1939 "error" values */
    long counter_sig, checksum_sig;   /* unbound "...Counter" / "...Checksum" signals the node fills, -1 none */
    uint64_t counter;                 /* frames sent (the status message's AliveCounter) */
    int16_t quantity[RT_MAX_SIGNALS]; /* RT_OUT_* per signal, -1 unbound */
    double si_per_unit[RT_MAX_SIGNALS];
    bool is_status;
    bool is_fault_status; /* cfg.fault_status_msg */
    /* send on change (see "Send on change"); n_oc 0: cyclic only */
    int n_oc;
    int16_t oc_sig[RT_OC_MAX];   /* the signals that trigger a frame */
    double oc_delta[RT_OC_MAX];  /* their HilOnChangeDelta (the signal's unit) */
    double oc_last[RT_OC_MAX];   /* their value in the last frame sent (before the frame faults) */
    double oc_now[RT_OC_MAX];    /* their value this cycle (before the frame faults) */
    bool oc_req;                 /* this cycle: one of them moved by more than its delta */
    uint32_t gap_ticks;          /* GenMsgDelayTime in periods (>= 1) */
    int64_t last_tx_tick;        /* tick of the last frame sent, -1 none */
    uint64_t tokens, tokens_cap; /* token bucket, in 1e-6 frames */
    uint64_t refill_per_tick;    /* HilSpontRate x period in us = 1e-6 frames per period */
    int64_t bucket_tick;         /* tick the bucket was refilled to */
} rt_tx_msg;

typedef struct rt_source {
    const dbc_message *msg;
    long sig[RT_IN_COUNT];       /* signal index per input quantity, -1 if none */
    double si_per_unit[RT_IN_COUNT];
    long counter_sig, checksum_sig;
    uint64_t timeout_ticks;
    int64_t last_tick;           /* tick of the last accepted frame, -1 never */
    int64_t last_counter;        /* -1 none yet */
    uint32_t counter_repeats;    /* frames in a row with the same counter value */
    int64_t last_rx_ns;          /* receive time of the last frame that passed DLC..counter, 0 none */
    uint32_t bad_run;            /* consecutive bad frames */
    bool invalid;                /* disqualified: bad_run >= bad_frames_failsafe */
    double value[RT_IN_COUNT];   /* last accepted values (SI); NAN if absent */
} rt_source;

typedef struct rt_status_sigs {
    long running, fault, timeout, source, overruns, step_max, alive, checksum;
    long failsafe, invalid, input_errors, late, watchdog;
    long faults_active, fault_switched;
} rt_status_sigs;

/* Kinds of bad input frames: bit numbers of Status_InputErrors. */
enum { RT_MON_COUNTER, RT_MON_CHECKSUM, RT_MON_DLC, RT_MON_RANGE, RT_MON_RATE, RT_MON_IMPOSTOR, RT_MON_KINDS };

/* One record entry: a frame and when / which way it went. */
typedef struct rt_record_entry {
    int64_t ts_ns;               /* CLOCK_REALTIME (or virtual) ns */
    struct canfd_frame frame;    /* a classic frame in the first CAN_MTU bytes, or an FD frame */
    bool fd;
    char dir;                    /* 'R' received, 'T' sent */
} rt_record_entry;

#define RT_RECORD_WBUF (64u * 1024u)   /* the writer's buffer of whole lines */

typedef struct rt_node {
    rt_config cfg;
    const dbc_db *db;
    const dbc_map *map;
    ab_model model;
    ab_input input;
    int n_tx;
    rt_tx_msg tx[RT_MAX_TX_MSGS];
    int n_src;
    rt_source src[RT_MAX_SOURCES];
    const dbc_message *status;
    rt_status_sigs st;
    uint64_t step_max_ns;        /* since the last status frame */
    int64_t period_ns;
    int64_t t0_ns;               /* clock value of tick 0 */
    int64_t k_last;              /* tick of the last cycle, -1 before the first */
    int64_t in_pending_ts_ns;    /* rx timestamp of a pedal frame not yet answered, 0 none */
    double pedal_hold[RT_IN_COUNT];
    unsigned latch_input_errors; /* 1 << RT_MON_*, since the last status frame */
    int n_stage;                 /* entries in stage */
    bool latch_failsafe, latch_invalid, latch_late, latch_watchdog; /* since the last status frame */
    bool latch_fault_switched;                                      /* a fault switched since the last status frame */
    bool real_clock;             /* stamp sends with CLOCK_REALTIME (rt_start sets it) */
    struct can_rx_frame rx[RT_RX_BATCH];
    rt_stats stats;
    rt_scenario scn;                       /* the scenario (a copy), n_events 0 = none */
    struct rt_delay_line {                 /* scenario: delay MESSAGE (FIFO of frames in flight) */
        uint32_t head, count;
        int64_t due[RT_DELAY_FRAMES]; /* tick at which the frame leaves */
        struct can_frame frame[RT_DELAY_FRAMES];
    } delay[RT_MAX_DELAYS];
    ab_effect_inst fx_all[AB_MAX_EFFECTS]; /* the vehicle's effects + the scenario's */
    rt_vehicle veh;                        /* vehicle layer, XBR/EBS, ABS plant (rt_vehicle.c) */
    struct rt_cmd {                        /* fault command (see "Fault command") */
        int src;                           /* index in src[], -1 none */
        int ack_tx;                        /* index in tx[] of the acknowledgement, -1 none */
        long mask, count, result, seq, target, id, refused, mask_hi, reason, mask_top; /* its signals, -1 absent */
        int fault[RT_CMD_IDS][RT_CMD_TARGETS]; /* index in scn.fault per id and target, -1 none */
        int out_tx[RT_CMD_TARGETS];            /* ids 16-26: target k -> index in tx[], -1 none */
        int slot0;                             /* ids 20-26: the RT_CMD_SIG_SLOTS pool from scn.fault[slot0], -1 none */
        int last_result, last_seq, last_id, last_target, last_reason;
    } cmd;
    /* record ring (SPSC: the cycle pushes, the writer pops) */
    rt_record_entry *ring;       /* RT_RECORD_RING entries, allocated by rt_node_init when cfg.record */
    rt_record_entry *stage;      /* a cycle's received frames, pushed in time order (RT_RECORD_STAGE) */
    _Atomic uint64_t ring_head, ring_tail;
    _Atomic uint64_t rec_written, rec_errors;
    char *rec_buf;               /* the writer's RT_RECORD_WBUF bytes of whole lines */
    /* loop control */
    atomic_bool stop;
    atomic_bool running;
    atomic_bool started;         /* set once by the cycle thread when it has set t0 */
    struct can_transport *tp;    /* the loop's transport (rt_start) */
    struct can_transport *mon;   /* the counting transport of every other ID (rt_node_set_monitor), NULL none */
    atomic_int snapshot_req;     /* 1 requested, 2 ready */
    rt_stats *snapshot;          /* allocated at init */
    rt_stats *snapshot2;         /* rt_supervise's copy, allocated at init */
    _Atomic int64_t stop_req_ns;  /* CLOCK_MONOTONIC of the first rt_stop, 0 none */
    int64_t stop_to_end_ns;       /* from rt_stop to the loop's end, -1 if not stopped */
    pthread_t thread, writer;
    bool thread_started, writer_started;
    char warn[256];
} rt_node;

/* Bind a node: resolve the map's bindings into input sources and output
 * messages, initialise the model with `params` and `mode`. db and map must
 * outlive the node. Allocates (the record ring and the stats snapshot); call
 * before the loop. Returns 0, or -1 with a message in err. Warnings (output
 * messages without a cycle time) go to node->warn. */
int rt_node_init(rt_node *n, const rt_config *cfg, const dbc_db *db, const dbc_map *map,
                 const ab_params *params, ab_mode mode, const ab_effect_inst *fx, int n_fx,
                 char *err, size_t errlen);
void rt_node_free(rt_node *n);

/* Flood protection (the input ID filters): the node's own IDs (every input
 * message and every output message, data frames; 29-bit IDs as
 * CAN_EFF_FLAG | id) as kernel acceptance filters (socketcan.h).  inverted:
 * each entry with CAN_INV_FILTER, for a socket opened with join_filters, which
 * then receives everything else.  The node reads its input transport (these
 * IDs: its own receive queue, which a flood of other IDs cannot fill) and,
 * after it, at most RT_RX_BATCH frames per cycle (64 000 frames/s at 1 kHz,
 * more than a 1 Mbit/s bus carries; the rest of a vcan flood is dropped by
 * the kernel and counted) from the monitor transport (rt_node_set_monitor: the other IDs, RTR frames, counted
 * as unknown / ignored / rtr; its kernel drops in stats.mon_kernel_drops).
 * `airbrake hil` opens both on --iface.  Returns the number of filters, or
 * -1 when more than max would be needed. */
int rt_node_input_filters(const rt_node *n, struct can_filter *f, size_t max, bool inverted);
void rt_node_set_monitor(rt_node *n, struct can_transport *mon);

/* Set the clock value of tick 0 (rt_start does this; replay uses the first
 * frame's time). */
void rt_node_set_t0(rt_node *n, int64_t t0_ns);

/* The FD-frame sink of the record (can_sock_set_fd_sink; node = the rt_node):
 * pushes a received CAN FD frame into the record ring. rt_start installs it. */
void rt_record_fd_frame(void *node, const struct canfd_frame *f, int64_t ts_ns);

/* One cycle at clock value now_ns (on the clock of t0). wall_ns stamps the
 * frames sent in the record (CLOCK_REALTIME for the real loop, the virtual
 * time for replay). Returns the number of ticks stepped (>= 1). The caller
 * measures latency/compute; rt_node_account adds them to the stats. */
int rt_node_cycle(rt_node *n, struct can_transport *t, int64_t now_ns, int64_t wall_ns);
void rt_node_account(rt_node *n, int64_t latency_ns, int64_t compute_ns);

/* Load a database and map: from files, or the defaults when a path is NULL.
 * Returns 0, or -1 with a message. Release with dbc_map_free / dbc_free. */
int rt_load_dbc(const char *dbc_path, const char *map_path, dbc_db **db, dbc_map **map, char *err,
                size_t errlen);

/* ---- the real-time loop ----
 * Overrun: a cycle that wakes so late that one or more ticks had no cycle of
 * their own (see 1. above). A late wake-up that still falls within its own
 * period is not an overrun; it shows in the latency histogram. */
int rt_start(rt_node *n, struct can_transport *t, char *err, size_t errlen);
void rt_stop(rt_node *n);            /* async-signal-safe */
/* Block SIGINT, SIGTERM and SIGUSR1 in the calling thread (and in the
 * threads it creates afterwards): call before rt_start, so that the signals
 * go to rt_supervise's sigtimedwait and never interrupt the cycle thread. */
void rt_block_signals(void);
/* Until the loop ends: SIGUSR1 prints the stats to `report`; SIGINT or
 * SIGTERM stop the loop (it ends within one period: stop_to_end_ns).
 * Returns the signal that stopped it, or 0 when it ended by duration. */
int rt_supervise(rt_node *n, FILE *report);
bool rt_running(const rt_node *n);
/* Wait for the loop and the record writer to end; flushes the record. */
void rt_join(rt_node *n);
/* Consistent copy of the stats while the loop runs (waits at most ~100 ms
 * for the next cycle; copies directly when the loop is not running). */
void rt_stats_snapshot(rt_node *n, rt_stats *out);

/* Human-readable summary and JSON of the stats. */
void rt_stats_print(FILE *f, const rt_stats *s, uint32_t period_us);
int rt_stats_json(FILE *f, const rt_stats *s, uint32_t period_us);

/* ---- replay ---- */
#define RT_REPLAY_MAX_GAP_US 60000000u             /* 60 s between consecutive frames */
#define RT_REPLAY_MAX_OUT_BYTES (1024ull << 20)    /* 1 GiB of output log */

typedef struct rt_replay_result {
    uint64_t frames_in, frames_out, ticks;
} rt_replay_result;

typedef struct rt_replay_opts {
    uint64_t tail_us;        /* keep running this long after the last input frame [0] */
    const char *iface;       /* replay the frames of this interface; NULL: the log must have one [NULL] */
    bool sort;               /* order the frames by timestamp (stable) instead of refusing a decrease [false] */
    uint64_t max_gap_us;     /* longest gap between consecutive frames [RT_REPLAY_MAX_GAP_US] */
    uint64_t max_out_bytes;  /* refuse a replay whose output could exceed this [RT_REPLAY_MAX_OUT_BYTES] */
} rt_replay_opts;

void rt_replay_opts_defaults(rt_replay_opts *o);

/* Run the node over the frames of `in` (a candump log, a regular file) on
 * the virtual clock and write its frames to `out` (NULL: not written).
 * opts NULL: the defaults. The node must be freshly initialised.
 *
 * Input checks (each an error naming file:line, before any cycle runs): a
 * timestamp >= 9e9 s (its ns would overflow int64); frames of a second
 * interface without opts->iface; a timestamp earlier than the previous
 * frame's (unless opts->sort); a gap longer than opts->max_gap_us between
 * consecutive frames; a log whose output bound exceeds opts->max_out_bytes.
 * The output bound: each output message at most once per cycle time over
 * the span (first to last frame, plus the tail), times the longest line
 * (62 bytes with a 15-character interface name): with the default DBC 1 h
 * of input is at most ~60 MB, the 1 GiB limit ~17 h.
 * Returns 0, or -1 with a message. */
int rt_replay(rt_node *n, const char *in, FILE *out, const rt_replay_opts *opts, rt_replay_result *res, char *err,
              size_t errlen);

/* Compare two candump logs signal by signal through db: the k-th frame of
 * each message ID in `got` against the k-th in `expected`. tolerance_spec:
 * NULL/"" exact; "VALUE" for every signal; "SIG=VALUE,MSG.SIG=VALUE,VALUE"
 * per signal (physical units of the DBC) with an optional default. Frames
 * whose timestamps differ by more than time_tol_us also mismatch. Prints the
 * first and the largest deviation to `report`. Returns 0 equal within
 * tolerance, 1 mismatch, -1 error (message in err). */
int rt_compare_logs(const dbc_db *db, const char *got, const char *expected, const char *tolerance_spec,
                    uint64_t time_tol_us, FILE *report, char *err, size_t errlen);

#endif
