/*
 * {{name}}: an operator in C, acting on the world. A soft spring pulling the tool toward a
 * point, f = stiffness (point - x_tool), its magnitude capped at max_force; in N, world frame,
 * applied at the tool during the next plant step.
 *
 *     [plugins.config]
 *     point = [0.3, 0.25, 0.4]   # m
 *     stiffness = 20.0           # N/m, non-negative
 *     max_force = 2.0            # N, non-negative
 *
 * The contract (symbol, lifecycle, ownership, errors) is at the top of invar_plugin.h.
 */
{{common_head}}
typedef struct {
    double point[3], stiffness, max_force;
} State;

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info, InvarCreateResult *out) {
    static const char *const known[] = {"point", "stiffness", "max_force"};
    double point[3], stiffness = NAN, max_force = NAN;
    size_t n = 0;
    int r;
    (void)info;
    if (!known_keys(config, len, known, 3, out)) return status(INVAR_STATUS_BAD_CONFIG);
    r = invar_config_numbers(config, len, "point", point, 3, &n);
    if (r != INVAR_CONFIG_FOUND || n != 3) return invar_config_error(out, "point", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "3 numbers (m)");
    r = invar_config_number(config, len, "stiffness", &stiffness);
    if (r != INVAR_CONFIG_FOUND || !(stiffness >= 0.0 && isfinite(stiffness)))
        return invar_config_error(out, "stiffness", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a non-negative number (N/m)");
    r = invar_config_number(config, len, "max_force", &max_force);
    if (r != INVAR_CONFIG_FOUND || !(max_force >= 0.0 && isfinite(max_force)))
        return invar_config_error(out, "max_force", r == INVAR_CONFIG_FOUND ? INVAR_CONFIG_WRONG_TYPE : r, "a non-negative number (N)");
    State *s = (State *)malloc(sizeof *s);
    if (s == NULL) return status(INVAR_STATUS_ERROR);
    memcpy(s->point, point, sizeof point);
    s->stiffness = stiffness;
    s->max_force = max_force;
    out->instance = s;
    return status(INVAR_STATUS_OK);
}

static InvarStatus tick(void *instance, InvarFrame *f, InvarRowSlot slot) {
    const State *s = (const State *)instance;
    double norm = 0.0;
    int i;
    (void)slot;
    for (i = 0; i < 3; i++) {
        f->operator_force[i] = s->stiffness * (s->point[i] - f->tool_position[i]);
        norm += f->operator_force[i] * f->operator_force[i];
    }
    norm = sqrt(norm);
    if (norm > s->max_force)
        for (i = 0; i < 3; i++) f->operator_force[i] *= s->max_force / norm;
    return status(INVAR_STATUS_OK);
}

static void destroy(void *instance) { free(instance); }

static const InvarPluginDeclaration DECLARATION = {
    INVAR_ABI_VERSION, sizeof(InvarPluginDeclaration), sizeof(InvarFrame), InvarPluginKind_Operator, "{{name}}",
    INVAR_FIELD_ROBOT,          /* reads: the tool's position */
    INVAR_FIELD_OPERATOR_FORCE, /* writes */
    create, tick, destroy, NULL, NULL, NULL, NULL, /* no evaluate, no snapshots, no allocation count */
};

INVAR_EXPORT const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
