# Builds the C plugin on its own (cargo builds it with the workspace, through build.rs):
#   make            -> libinvar_plugin_c_pd.so (.dylib on macOS)
INCLUDE ?= ../../crates/invar-abi/include
CC ?= cc
CFLAGS ?= -O2
SUFFIX := $(if $(filter Darwin,$(shell uname -s)),dylib,so)
LIB := libinvar_plugin_c_pd.$(SUFFIX)

$(LIB): pd.c $(INCLUDE)/invar_plugin.h $(INCLUDE)/invar_config.h
	$(CC) $(CFLAGS) -std=c11 -Wall -Wextra -Werror -fPIC -shared -fvisibility=hidden -I$(INCLUDE) -o $@ pd.c -lm

clean:
	rm -f $(LIB)

.PHONY: clean
