# {{name}}: an Invar {{kind}} plugin in C.
#   make        builds {{libfile}}
#   make run    runs scenes/{{name}}.toml (writes {{name}}.rrd)
#   make test   runs it headless; fails if a plugin faulted{{violation_doc}}
INVAR ?= {{invar}}
INCLUDE ?= {{include}}
CC ?= cc
CFLAGS ?= -O2

{{libfile}}: {{name}}.c
	$(CC) $(CFLAGS) -std=c11 -Wall -Wextra -Werror -fPIC -shared -fvisibility=hidden -I$(INCLUDE) -o $@ {{name}}.c -lm

run: {{libfile}}
	$(INVAR) run scenes/{{name}}.toml --plugin-dir .

test: {{libfile}}
	$(INVAR) run scenes/{{name}}.toml --plugin-dir . --headless --quiet --fail-on-fault{{violation_flag}}

clean:
	rm -f {{libfile}} {{name}}.rrd

.PHONY: run test clean
