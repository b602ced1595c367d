#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "invar_config.h"
#include "invar_plugin.h"

static InvarStatus status(int32_t code) {
    InvarStatus s;
    s.code = code;
    return s;
}

/* 1 if every key of the config is one of `known`; else 0, with the refusal in out->error. */
static int known_keys(const uint8_t *config, size_t len, const char *const *known, size_t n, InvarCreateResult *out) {
    char key[64];
    if (invar_config_first_unknown(config, len, known, n, key, sizeof key)) {
        invar_config_unknown_key(out, key);
        return 0;
    }
    return 1;
}
