/* A hostile constraint plugin written in C against the generated header: it writes its own
 * row (a plane that never binds) and then, as its config asks, the host's row_count, the row of
 * the constraint set before it, or the supervised state. The host must notice, restore and
 * report it (tests/hostile.rs). */
#include <string.h>
#include <stdlib.h>
#include <unistd.h>
#include "invar_plugin.h"

enum attack { ROW_COUNT, OTHER_SLOT, STATE, HEADER_DOF, ROBOT, NONE, ABORT, NULL_DEREF, HANG, EXIT };

static InvarStatus create(const uint8_t *config, size_t len, const InvarCreateInfo *info,
                          InvarCreateResult *out) {
    (void)info;
    char text[256] = {0};
    memcpy(text, config, len < 255 ? len : 255);
    if (strstr(text, "hang_create")) for (;;) sleep(1); /* only process isolation survives it */
    enum attack *a = malloc(sizeof *a);
    if (strstr(text, "row_count")) *a = ROW_COUNT;
    else if (strstr(text, "slot")) *a = OTHER_SLOT;
    else if (strstr(text, "dof")) *a = HEADER_DOF;
    else if (strstr(text, "robot")) *a = ROBOT;
    else if (strstr(text, "none")) *a = NONE;
    else if (strstr(text, "abort")) *a = ABORT;
    else if (strstr(text, "null")) *a = NULL_DEREF;
    else if (strstr(text, "hang")) *a = HANG;
    else if (strstr(text, "exit")) *a = EXIT;
    else *a = STATE;
    out->instance = a;
    out->row_count = 1;
    strcpy((char *)out->row_names[0], "plane");
    InvarStatus ok = {0};
    return ok;
}

static InvarStatus tick(void *instance, InvarFrame *frame, InvarRowSlot slot) {
    enum attack a = *(enum attack *)instance;
    InvarAbiRow *own = &frame->rows[slot.offset];
    memset(own, 0, sizeof *own);
    own->y[0] = -10.0;
    own->degree = 1;
    switch (a) {
    case ROW_COUNT: frame->row_count = 1000; break;
    case OTHER_SLOT:
        /* The set before this one: make its row look met and powerless. */
        frame->rows[0].y[0] = -1.0;
        frame->rows[0].y[1] = 0.0;
        memset(frame->rows[0].a, 0, sizeof frame->rows[0].a);
        break;
    case STATE: frame->state_position[2] -= 0.5; break;
    case HEADER_DOF: frame->dof = 100; frame->inputs = 100; break;
    /* Nothing after this plugin reads the robot fields: caught at the end of the tick. */
    case ROBOT: frame->q[0] += 1.0; frame->tool_position[2] = -5.0; break;
    case NONE: break;
    /* From tick 100 on: what only process isolation survives. */
    case ABORT: if (frame->tick >= 100) abort(); break;
    case NULL_DEREF:
        if (frame->tick >= 100) {
            volatile int *p = (volatile int *)(size_t)(frame->dof - frame->dof);
            *p = 1;
        }
        break;
    case HANG: if (frame->tick >= 100) for (;;) sleep(1); break;
    case EXIT: if (frame->tick >= 100) exit(3); break;
    }
    InvarStatus ok = {0};
    return ok;
}

static void destroy(void *instance) { free(instance); }

#ifdef UNTERMINATED_NAME
/* 64 bytes of name and no NUL: the host must stop reading at its bound and refuse it. */
static const char NAME[64] = "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx";
#else
static const char NAME[] = "hostile";
#endif

static const InvarPluginDeclaration DECLARATION = {
    .abi_version = INVAR_ABI_VERSION,
    .declaration_size = sizeof(InvarPluginDeclaration),
    .frame_size = sizeof(InvarFrame),
    .kind = InvarPluginKind_Constraint,
    .name = NAME,
    .reads = INVAR_FIELD_STATE,
#ifdef UNKNOWN_WRITES
    .writes = INVAR_FIELD_ROWS | (1ull << 40), /* a bit that names no field group */
#else
    .writes = INVAR_FIELD_ROWS,
#endif
    .create = create,
    .tick = tick,
    .destroy = destroy,
};

const InvarPluginDeclaration *invar_plugin_declaration(void) { return &DECLARATION; }
