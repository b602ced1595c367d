/*
 * `c-pd`: the paper's tracking controller (19) as a C plugin, the same law as the Rust
 * plugins/pd: u = kp (x_d - x) + kd (xd_d - xd) + xdd_d on the supervised double integrator.
 *
 *     [[plugins]]
 *     name = "pd"
 *     kind = "nominal"
 *     path = "invar_plugin_c_pd"
 *     [plugins.config]
 *     kp = 200.0      # 1/s², positive
 *     kd = 28.28      # 1/s; default 2·√kp (critical damping)
 *
 * Build it alone with `make` (see the Makefile); cargo builds it with the workspace (build.rs).
 */

#include <math.h>
#include <stdlib.h>

#include "invar_config.h"
#include "invar_plugin.h"

typedef struct {
    double kp, kd;
    InvarLogFn log;
    void *log_context;
} Pd;

static InvarStatus status(int32_t code) {
    InvarStatus s;
    s.code = code;
    return s;
}

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info,
                          InvarCreateResult *out) {
    static const char *const known[] = {"kp", "kd"};
    char unknown[64];
    double kp = NAN, kd = NAN;
    int r;
    if (invar_config_first_unknown(config, len, known, 2, unknown, sizeof unknown))
        return invar_config_unknown_key(out, unknown);
    r = invar_config_number(config, len, "kp", &kp);
    if (r != INVAR_CONFIG_FOUND) return invar_config_error(out, "kp", r, "a positive number (1/s²)");
    if (!(kp > 0.0 && isfinite(kp))) return invar_config_error(out, "kp", INVAR_CONFIG_WRONG_TYPE, "a positive number (1/s²)");
    kd = 2.0 * sqrt(kp);
    r = invar_config_number(config, len, "kd", &kd);
    if (r < 0 || !(kd >= 0.0 && isfinite(kd)))
        return invar_config_error(out, "kd", INVAR_CONFIG_WRONG_TYPE, "a non-negative number (1/s)");

    Pd *pd = (Pd *)malloc(sizeof *pd);
    if (pd == NULL) return status(INVAR_STATUS_ERROR);
    pd->kp = kp;
    pd->kd = kd;
    pd->log = info->log;
    pd->log_context = info->log_context;
    out->instance = pd;
    out->row_count = 0;
    return status(INVAR_STATUS_OK);
}

static InvarStatus tick(void *instance, InvarFrame *f, InvarRowSlot slot) {
    const Pd *pd = (const Pd *)instance;
    uint32_t i;
    (void)slot;
    for (i = 0; i < f->inputs; i++) {
        f->u_nominal[i] = pd->kp * (f->reference_position[i] - f->state_position[i]) +
                          pd->kd * (f->reference_velocity[i] - f->state_velocity[i]) +
                          f->reference_acceleration[i];
    }
    return status(INVAR_STATUS_OK);
}

static void destroy(void *instance) { free(instance); }

static const InvarPluginDeclaration DECLARATION = {
    INVAR_ABI_VERSION,
    sizeof(InvarPluginDeclaration),
    sizeof(InvarFrame),
    InvarPluginKind_Nominal,
    "c-pd",
    INVAR_FIELD_STATE | INVAR_FIELD_REFERENCE, /* reads */
    INVAR_FIELD_U_NOMINAL,                     /* writes */
    create,
    tick,
    destroy,
    NULL, /* evaluate: constraint sets only */
    NULL, /* save_state: stateless, nothing to snapshot */
    NULL, /* load_state */
    NULL, /* allocations: not counted */
};

INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
