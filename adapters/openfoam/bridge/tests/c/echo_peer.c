/* A transport test peer in C (valid C and C++): links libcfddem_bridge.so through
 * cfddem_bridge.h exactly as cfddemFoam does, sends a 3 x 2 x 2 mesh of unit cells and answers
 * each step with the known function of cfddem_bridge::testing::echo. Not OpenFOAM. */
#include "cfddem_bridge.h"
#include <stdio.h>

#define NX 3
#define NY 2
#define NZ 2
#define N (NX * NY * NZ)

static int fail(const char *what, int rc) {
    fprintf(stderr, "c echo peer: %s failed (%d): %s\n", what, rc, cfddem_bridge_last_error());
    return 2;
}

int main(void) {
    static double centres[3 * N], volumes[N], bounds[6 * N];
    int c = 0;
    for (int k = 0; k < NZ; ++k)
        for (int j = 0; j < NY; ++j)
            for (int i = 0; i < NX; ++i, ++c) {
                double lo[3] = {(double)i, (double)j, (double)k};
                for (int a = 0; a < 3; ++a) {
                    centres[3 * c + a] = lo[a] + 0.5;
                    bounds[6 * c + a] = lo[a];
                    bounds[6 * c + 3 + a] = lo[a] + 1.0;
                }
                volumes[c] = 1.0;
            }
    CfddemBridge *b = cfddem_bridge_open(NULL, 0, 1, 0.0);
    if (!b) return fail("open", -1);
    CfddemRunInfo info;
    int rc = cfddem_bridge_handshake(b, N, centres, volumes, bounds, &info);
    if (rc != CFDDEM_OK) return fail("handshake", rc);
    for (;;) {
        CfddemStepIn in;
        rc = cfddem_bridge_receive_step(b, &in);
        if (rc != CFDDEM_OK) return fail("receive_step", rc);
        if (in.command == CFDDEM_CMD_STOP) break;
        CfddemStepOut out;
        rc = cfddem_bridge_loan_reply(b, &out);
        if (rc != CFDDEM_OK) return fail("loan_reply", rc);
        if (in.n_cells != N || out.n_cells != N) return fail("cell count", -4);
        for (int q = 0; q < N; ++q) {
            const double *f = in.force_density + 3 * q, *vp = in.particle_velocity + 3 * q;
            double eps = in.void_fraction[q], K = in.implicit_coefficient[q];
            out.velocity[3 * q + 0] = 2.0 * f[0] + vp[0] + eps;
            out.velocity[3 * q + 1] = 2.0 * f[1] + vp[1];
            out.velocity[3 * q + 2] = 2.0 * f[2] + vp[2] + K;
            for (int a = 0; a < 3; ++a) {
                out.pressure_gradient[3 * q + a] = f[a] - centres[3 * q + a];
                out.viscous_stress_divergence[3 * q + a] = vp[a] * K;
            }
            out.pressure[q] = 10.0 * eps + (double)in.step + in.time;
        }
        CfddemStepReport report = {in.time + in.dt, 1e-3, 0.25e-3, in.step, 0.1, 1e-12};
        rc = cfddem_bridge_send_reply(b, &report);
        if (rc != CFDDEM_OK) return fail("send_reply", rc);
    }
    cfddem_bridge_close(b);
    return 0;
}
