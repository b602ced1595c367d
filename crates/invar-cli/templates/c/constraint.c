/*
 * {{name}}: a constraint set in C with one row, the half-space n·x <= offset for the
 * supervised point (3 inputs): y = n̂·x - offset <= 0 (m), ẏ = n̂·ẋ, ÿ = n̂·u. Relative degree
 * 2, gamma < 0 the braking (m/s²) the arm can always count on against the plane.
 *
 *     [plugins.config]
 *     normal = [0.0, 0.0, 1.0]   # outward (normalised here)
 *     offset = 0.42              # m
 *     gamma = -30.0              # m/s², negative
 *
 * `rows` is a pure function of the frame, exported as both tick and evaluate (the host also
 * evaluates the rows on the plant's true state). The contract is at the top of invar_plugin.h.
 */
{{common_head}}
typedef struct {
    double normal[3], offset, gamma;
} State;

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info, InvarCreateResult *out) {
    static const char *const known[] = {"normal", "offset", "gamma"};
    double normal[3], offset = NAN, gamma = NAN, norm;
    size_t n = 0;
    int r;
    if (info->inputs != 3) {
        snprintf((char *)out->error, INVAR_ERROR_BYTES, "a plane bounds a 3-D point; the supervised system has %u inputs",
                 info->inputs);
        return status(INVAR_STATUS_BAD_CONFIG);
    }
    if (!known_keys(config, len, known, 3, out)) return status(INVAR_STATUS_BAD_CONFIG);
    r = invar_config_numbers(config, len, "normal", normal, 3, &n);
    norm = r == INVAR_CONFIG_FOUND && n == 3 ? sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]) : 0.0;
    if (!(norm > 0.0 && isfinite(norm))) return invar_config_error(out, "normal", INVAR_CONFIG_WRONG_TYPE, "a non-zero vector of 3 numbers");
    r = invar_config_number(config, len, "offset", &offset);
    if (r != INVAR_CONFIG_FOUND || !isfinite(offset)) return invar_config_error(out, "offset", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a number (m)");
    r = invar_config_number(config, len, "gamma", &gamma);
    if (r != INVAR_CONFIG_FOUND || !(gamma < 0.0 && isfinite(gamma)))
        return invar_config_error(out, "gamma", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a negative number (m/s²)");
    State *s = (State *)malloc(sizeof *s);
    if (s == NULL) return status(INVAR_STATUS_ERROR);
    for (n = 0; n < 3; n++) s->normal[n] = normal[n] / norm;
    s->offset = offset;
    s->gamma = gamma;
    out->instance = s;
    out->row_count = 1;
    snprintf((char *)out->row_names[0], INVAR_NAME_BYTES, "plane");
    return status(INVAR_STATUS_OK);
}

static InvarStatus rows(const void *instance, InvarFrame *f, InvarRowSlot slot) {
    const State *s = (const State *)instance;
    InvarAbiRow *row = &f->rows[slot.offset];
    int i;
    memset(row, 0, sizeof *row);
    for (i = 0; i < 3; i++) {
        row->y[0] += s->normal[i] * f->state_position[i];
        row->y[1] += s->normal[i] * f->state_velocity[i];
        row->a[i] = s->normal[i];
    }
    row->y[0] -= s->offset;
    row->degree = 2;
    row->unit = INVAR_UNIT_METRE;
    row->gamma = s->gamma;
    row->b = 0.0;
    row->scale = 1.0;
    return status(INVAR_STATUS_OK);
}

static InvarStatus tick(void *instance, InvarFrame *f, InvarRowSlot slot) { return rows(instance, f, slot); }

static void destroy(void *instance) { free(instance); }

static const InvarPluginDeclaration DECLARATION = {
    INVAR_ABI_VERSION, sizeof(InvarPluginDeclaration), sizeof(InvarFrame), InvarPluginKind_Constraint, "{{name}}",
    INVAR_FIELD_STATE, /* reads */
    INVAR_FIELD_ROWS,  /* writes: its own slot */
    create, tick, destroy, rows, NULL, NULL, NULL, /* evaluate; no snapshots, no allocation count */
};

INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
