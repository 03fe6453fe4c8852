CC ?= cc
CFLAGS ?= -O2 -Wall -Wextra
LDLIBS = -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixband -lsundials_sunlinsolband -lm

cvode_band: cvode_band.c
	$(CC) $(CFLAGS) -o $@ $< $(LDLIBS)

clean:
	rm -f cvode_band

.PHONY: clean
