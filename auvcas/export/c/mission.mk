# Build the auvcas standalone mission: `make` -> ./mission (prints the final state last).
CFLAGS ?= -O2 -Wall -Wextra
LDLIBS = -lm

all: mission dynamics.o

mission: mission.c mission_data.h auvcas_loop.c auvcas_cl.c auvcas_loop.h auvcas_cl.h auvcas_config.h
	$(CC) $(CFLAGS) -o $@ mission.c auvcas_loop.c auvcas_cl.c $(LDLIBS)

dynamics.o: dynamics.c dynamics.h
	$(CC) $(CFLAGS) -c -o $@ dynamics.c

clean:
	rm -f mission dynamics.o

.PHONY: all clean
