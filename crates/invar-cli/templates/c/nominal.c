/*
 * {{name}}: a nominal controller in C. It tracks the reference on the supervised double
 * integrator, u = kp (x_d - x) + kd (xd_d - xd) + xdd_d: an acceleration, m/s² when the tool
 * (or a reference) is supervised, rad/s² per revolute joint when the joints are.
 *
 *     [plugins.config]
 *     kp = 200.0   # 1/s², positive
 *     kd = 28.28   # 1/s, default 2·√kp
 *
 * The contract (symbol, lifecycle, ownership, errors) is at the top of invar_plugin.h.
 */
{{common_head}}
typedef struct {
    double kp, kd;
} State;

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info, InvarCreateResult *out) {
    static const char *const known[] = {"kp", "kd"};
    double kp = NAN, kd;
    int r;
    (void)info;
    if (!known_keys(config, len, known, 2, out)) return status(INVAR_STATUS_BAD_CONFIG);
    r = invar_config_number(config, len, "kp", &kp);
    if (r != INVAR_CONFIG_FOUND || !(kp > 0.0 && isfinite(kp)))
        return invar_config_error(out, "kp", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a positive number (1/s²)");
    kd = 2.0 * sqrt(kp);
    r = invar_config_number(config, len, "kd", &kd);
    if (r < 0 || !(kd >= 0.0 && isfinite(kd)))
        return invar_config_error(out, "kd", INVAR_CONFIG_WRONG_TYPE, "a non-negative number (1/s)");
    State *s = (State *)malloc(sizeof *s);
    if (s == NULL) return status(INVAR_STATUS_ERROR);
    s->kp = kp;
    s->kd = kd;
    out->instance = s;
    return status(INVAR_STATUS_OK);
}

static InvarStatus tick(void *instance, InvarFrame *f, InvarRowSlot slot) {
    const State *s = (const State *)instance;
    uint32_t i;
    (void)slot;
    for (i = 0; i < f->inputs; i++)
        f->u_nominal[i] = s->kp * (f->reference_position[i] - f->state_position[i]) +
                          s->kd * (f->reference_velocity[i] - f->state_velocity[i]) + f->reference_acceleration[i];
    return status(INVAR_STATUS_OK);
}

static void destroy(void *instance) { free(instance); }

static const InvarPluginDeclaration DECLARATION = {
    INVAR_ABI_VERSION, sizeof(InvarPluginDeclaration), sizeof(InvarFrame), InvarPluginKind_Nominal, "{{name}}",
    INVAR_FIELD_STATE | INVAR_FIELD_REFERENCE, /* reads */
    INVAR_FIELD_U_NOMINAL,                     /* writes */
    create, tick, destroy, NULL, NULL, NULL, NULL, /* no evaluate, no snapshots, no allocation count */
};

INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
