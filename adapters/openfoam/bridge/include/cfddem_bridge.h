/*
 * cfddem_bridge.h — the whole interface between an OpenFOAM solver (cfddemFoam) and cfddem.
 *
 * The library behind it is a Rust cdylib in this repository (adapters/openfoam/bridge); it is the
 * solver's only contact with iceoryx2. The solver sends its mesh once, then loops: receive a step
 * (void fraction and exchange fields, read in place from shared memory), solve, write u, grad p,
 * div tau and p straight into a loaned shared-memory reply, send it.
 *
 * Conventions
 *  - SI units. p and grad p in Pa and Pa/m (dynamic pressure times rho if the solver is kinematic),
 *    INCLUDING the hydrostatic part, as the built-in wc solver reports them: the DEM takes buoyancy
 *    from -V_p grad p.
 *  - Vectors are interleaved x,y,z per cell (the memory layout of OpenFOAM's vectorField and of
 *    nalgebra's Vector3<f64>): a vector field of n cells is 3n doubles.
 *  - Cells are the rank's own cells in the rank's own order (OpenFOAM's local cell index). cfddem
 *    maps them to its mesh from the handshake.
 *  - Every call that waits gives up after the timeout passed to cfddem_bridge_open and reports a
 *    dead or hung peer; the library keeps a heartbeat to the peer while the solver is busy, so a
 *    long solve is not mistaken for a hang and a stopped (SIGSTOP) peer is.
 *  - Return codes: CFDDEM_OK (0) or a negative CFDDEM_E_*; cfddem_bridge_last_error() then gives a
 *    one-line message for the solver's FatalError.
 */
#ifndef CFDDEM_BRIDGE_H
#define CFDDEM_BRIDGE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CFDDEM_PROTOCOL_VERSION 1

enum {
    CFDDEM_OK = 0,
    CFDDEM_E_TIMEOUT = -1,   /* no message and no heartbeat from the peer within the timeout */
    CFDDEM_E_PEER_DEAD = -2, /* the peer's process is gone */
    CFDDEM_E_PROTOCOL = -3,  /* version or size mismatch, out-of-order message */
    CFDDEM_E_INVALID = -4,   /* bad argument */
    CFDDEM_E_IPC = -5        /* iceoryx2 failed (creating services, loaning memory, ...) */
};

/* What the DEM asks of the fluid for one step. */
enum {
    CFDDEM_CMD_INIT = 0,    /* take void_fraction as the initial epsilon; do not advance; reply */
    CFDDEM_CMD_ADVANCE = 1, /* advance from time to time + dt with these fields; reply */
    CFDDEM_CMD_STOP = 2     /* the run is over (or cfddem is stopping): write, exit 0; no reply */
};

typedef struct CfddemBridge CfddemBridge;

/* What cfddem tells the solver at the handshake. */
typedef struct {
    double end_time;        /* simulated end time, s */
    double coupling_dt;     /* nominal time between exchanges, s (each step carries its own dt) */
    int32_t semi_implicit;  /* 1: use implicit_coefficient and particle_velocity; 0: explicit only */
    int32_t reserved;
} CfddemRunInfo;

/* One step's input, read in place from shared memory; valid until cfddem_bridge_send_reply(). */
typedef struct {
    int32_t command;                      /* CFDDEM_CMD_* */
    int32_t reserved;
    int64_t step;                         /* exchange counter, 0 for INIT */
    double time;                          /* fluid time at the start of the step, s */
    double dt;                            /* advance by this, s (0 for INIT/STOP) */
    int64_t n_cells;
    const double* void_fraction;          /* n: epsilon at the END of the step */
    const double* force_density;          /* 3n: explicit momentum source on the fluid, N/m^3 */
    const double* implicit_coefficient;   /* n: K >= 0, kg/(m^3 s); implicit source K (v_p - u) */
    const double* particle_velocity;      /* 3n: mean particle velocity of the cell, m/s */
} CfddemStepIn;

/* The reply, loaned from shared memory: write the fields here directly, then send. */
typedef struct {
    int64_t n_cells;
    double* velocity;                     /* 3n, m/s */
    double* pressure_gradient;            /* 3n, Pa/m */
    double* viscous_stress_divergence;    /* 3n, N/m^3 */
    double* pressure;                     /* n, Pa */
} CfddemStepOut;

/* Costs of the step, for cfddem's cost split. */
typedef struct {
    double time;              /* fluid time reached, s */
    double solve_seconds;     /* wall seconds of the whole fluid step */
    double pressure_seconds;  /* of which the pressure equation(s) */
    int64_t fluid_steps;      /* fluid time steps taken so far in total */
    double max_courant;       /* largest Courant number of this step */
    double continuity_error;  /* OpenFOAM's global continuity error of this step */
} CfddemStepReport;

/* Opens this rank's channels of the run. run_id NULL: from the environment variable CFDDEM_RUN_ID.
 * timeout_seconds: how long any wait may go without a message or heartbeat from cfddem; 0 takes
 * CFDDEM_TIMEOUT (cfddem passes its choice there), else 5 s. A missing run id or a timeout that is
 * not a positive number of seconds is an error. Returns NULL on failure. */
CfddemBridge* cfddem_bridge_open(const char* run_id, int32_t rank, int32_t n_ranks, double timeout_seconds);

/* Sends this rank's mesh and receives the run information. Per cell: centre (3 doubles), volume,
 * and axis-aligned bounds (xmin, ymin, zmin, xmax, ymax, zmax). Rejects a peer of another protocol
 * version with CFDDEM_E_PROTOCOL and a message naming both versions. */
int32_t cfddem_bridge_handshake(CfddemBridge* b, int64_t n_cells, const double* centres,
                                const double* volumes, const double* bounds, CfddemRunInfo* info);

/* Waits for the next step. */
int32_t cfddem_bridge_receive_step(CfddemBridge* b, CfddemStepIn* in);

/* Loans the reply for the step just received. */
int32_t cfddem_bridge_loan_reply(CfddemBridge* b, CfddemStepOut* out);

/* Sends the loaned reply and releases the step input. */
int32_t cfddem_bridge_send_reply(CfddemBridge* b, const CfddemStepReport* report);

/* The last error of this thread, one line; never NULL. */
const char* cfddem_bridge_last_error(void);

/* Closes the channels and frees everything (also after an error). NULL is allowed. */
void cfddem_bridge_close(CfddemBridge* b);

#ifdef __cplusplus
}
#endif

#endif /* CFDDEM_BRIDGE_H */
