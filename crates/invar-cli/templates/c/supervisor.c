/*
 * {{name}}: a supervisor in C. A deliberately simple rule to start from, not invariance
 * control (the shipped invar_plugin_invariance is): u = u_nominal, except that for every row
 * of relative degree 2 at or past its boundary (y >= 0) and still moving out (ẏ > 0), u is
 * changed along the row's gradient a so that ÿ = a·u + b = -ẏ / brake_time. The inputs are
 * accelerations of the supervised system (m/s² for the tool).
 *
 *     [plugins.config]
 *     brake_time = 0.02   # s, positive
 *
 * The contract (symbol, lifecycle, ownership, errors) is at the top of invar_plugin.h.
 */
{{common_head}}
typedef struct {
    double brake_time;
} State;

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info, InvarCreateResult *out) {
    static const char *const known[] = {"brake_time"};
    double brake_time = NAN;
    int r;
    (void)info;
    if (!known_keys(config, len, known, 1, out)) return status(INVAR_STATUS_BAD_CONFIG);
    r = invar_config_number(config, len, "brake_time", &brake_time);
    if (r != INVAR_CONFIG_FOUND || !(brake_time > 0.0 && isfinite(brake_time)))
        return invar_config_error(out, "brake_time", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a positive number (s)");
    State *s = (State *)malloc(sizeof *s);
    if (s == NULL) return status(INVAR_STATUS_ERROR);
    s->brake_time = brake_time;
    out->instance = s;
    return status(INVAR_STATUS_OK);
}

static InvarStatus tick(void *instance, InvarFrame *f, InvarRowSlot slot) {
    const State *s = (const State *)instance;
    uint32_t i, j, k = f->inputs;
    (void)slot;
    memset(&f->supervisor, 0, sizeof f->supervisor);
    f->supervisor.feasible = 1;
    f->supervisor.proposition1 = 1;
    for (j = 0; j < k; j++) f->u_corrected[j] = f->u_nominal[j];
    for (i = 0; i < f->row_count && i < INVAR_MAX_ROWS; i++) {
        const InvarAbiRow *row = &f->rows[i];
        double norm2 = 0.0, now = row->b, want;
        for (j = 0; j < k; j++) norm2 += row->a[j] * row->a[j];
        if (row->degree != 2 || norm2 == 0.0) continue;
        f->supervisor.considered |= 1ull << (i < 63 ? i : 63);
        if (!(row->y[0] >= 0.0 && row->y[1] > 0.0)) continue;
        for (j = 0; j < k; j++) now += row->a[j] * f->u_corrected[j];
        want = -row->y[1] / s->brake_time;
        if (now > want) {
            for (j = 0; j < k; j++) f->u_corrected[j] += (want - now) / norm2 * row->a[j];
            f->supervisor.binding |= 1ull << (i < 63 ? i : 63);
        }
    }
    return status(INVAR_STATUS_OK);
}

static void destroy(void *instance) { free(instance); }

static const InvarPluginDeclaration DECLARATION = {
    INVAR_ABI_VERSION, sizeof(InvarPluginDeclaration), sizeof(InvarFrame), InvarPluginKind_Supervisor, "{{name}}",
    INVAR_FIELD_U_NOMINAL | INVAR_FIELD_ROWS, /* reads */
    INVAR_FIELD_U_CORRECTED,                  /* writes: u_corrected and the status */
    create, tick, destroy, NULL, NULL, NULL, NULL, /* no evaluate, no snapshots, no allocation count */
};

INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
