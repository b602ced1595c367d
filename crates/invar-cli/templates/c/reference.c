/*
 * {{name}}: a reference generator in C. A circle in the x–z plane,
 * x_d(t) = c + r (cos wt, 0, sin wt) with w = 2 pi / period, its velocity (m/s) and
 * acceleration (m/s²), for a supervised tool point (3 inputs).
 *
 *     [plugins.config]
 *     center = [0.2, 0.24, 0.37]   # m
 *     radius = 0.08                # m, positive
 *     period = 4.0                 # s, positive
 *
 * The contract (symbol, lifecycle, ownership, errors) is at the top of invar_plugin.h.
 */
{{common_head}}
typedef struct {
    double center[3], radius, omega;
} State;

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info, InvarCreateResult *out) {
    static const char *const known[] = {"center", "radius", "period"};
    double center[3], radius = NAN, period = NAN;
    size_t n = 0;
    int r;
    if (info->inputs != 3) {
        snprintf((char *)out->error, INVAR_ERROR_BYTES, "a circle is a 3-D path; the supervised system has %u inputs",
                 info->inputs);
        return status(INVAR_STATUS_BAD_CONFIG);
    }
    if (!known_keys(config, len, known, 3, out)) return status(INVAR_STATUS_BAD_CONFIG);
    r = invar_config_numbers(config, len, "center", center, 3, &n);
    if (r != INVAR_CONFIG_FOUND || n != 3) return invar_config_error(out, "center", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "3 numbers (m)");
    r = invar_config_number(config, len, "radius", &radius);
    if (r != INVAR_CONFIG_FOUND || !(radius > 0.0 && isfinite(radius)))
        return invar_config_error(out, "radius", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a positive number (m)");
    r = invar_config_number(config, len, "period", &period);
    if (r != INVAR_CONFIG_FOUND || !(period > 0.0 && isfinite(period)))
        return invar_config_error(out, "period", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a positive number (s)");
    State *s = (State *)malloc(sizeof *s);
    if (s == NULL) return status(INVAR_STATUS_ERROR);
    memcpy(s->center, center, sizeof center);
    s->radius = radius;
    s->omega = 2.0 * 3.14159265358979323846 / period;
    out->instance = s;
    return status(INVAR_STATUS_OK);
}

static InvarStatus tick(void *instance, InvarFrame *f, InvarRowSlot slot) {
    const State *s = (const State *)instance;
    double w = s->omega, r = s->radius, c = cos(w * f->time), sn = sin(w * f->time);
    (void)slot;
    f->reference_position[0] = s->center[0] + r * c;
    f->reference_position[1] = s->center[1];
    f->reference_position[2] = s->center[2] + r * sn;
    f->reference_velocity[0] = -r * w * sn;
    f->reference_velocity[1] = 0.0;
    f->reference_velocity[2] = r * w * c;
    f->reference_acceleration[0] = -r * w * w * c;
    f->reference_acceleration[1] = 0.0;
    f->reference_acceleration[2] = -r * w * w * sn;
    return status(INVAR_STATUS_OK);
}

static void destroy(void *instance) { free(instance); }

static const InvarPluginDeclaration DECLARATION = {
    INVAR_ABI_VERSION, sizeof(InvarPluginDeclaration), sizeof(InvarFrame), InvarPluginKind_Reference, "{{name}}",
    INVAR_FIELD_TIME,      /* reads */
    INVAR_FIELD_REFERENCE, /* writes */
    create, tick, destroy, NULL, NULL, NULL, NULL, /* no evaluate, no snapshots, no allocation count */
};

INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
