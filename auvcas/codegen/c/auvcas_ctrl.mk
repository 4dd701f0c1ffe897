# Makefile of the embeddable auvcas controller (written by auvcas codegen --controller-only).
# make        builds libauvcas_ctrl.a and the self-check
# make test   runs the self-check against vectors.csv (auvcas's sampled-data controller)
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Werror -pedantic -O2
OBJS = auvcas_ctrl.o auvcas_ctrl_table.o

all: libauvcas_ctrl.a auvcas_ctrl_test

%.o: %.c auvcas_ctrl.h auvcas_ctrl_config.h
	$(CC) $(CFLAGS) -c -o $@ $<

libauvcas_ctrl.a: $(OBJS)
	ar rcs $@ $(OBJS)

auvcas_ctrl_test: auvcas_ctrl_test.o libauvcas_ctrl.a
	$(CC) $(CFLAGS) -o $@ auvcas_ctrl_test.o libauvcas_ctrl.a -lm

test: auvcas_ctrl_test
	./auvcas_ctrl_test vectors.csv

clean:
	rm -f *.o libauvcas_ctrl.a auvcas_ctrl_test

.PHONY: all test clean
