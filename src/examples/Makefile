# The examples, built against an installed undulab with pkg-config:
#   PKG_CONFIG_PATH=PREFIX/lib/pkgconfig make -C src/examples [O=OUTDIR]
# (the CMake way: CMakeLists.txt). The programs get the library directory as their
# RUNPATH, so they run without LD_LIBRARY_PATH.
PKG_CONFIG ?= pkg-config
CC ?= cc
CFLAGS ?= -O2 -Wall -Wextra
O ?= .
UL_CFLAGS := $(shell $(PKG_CONFIG) --cflags undulab)
UL_LIBS := $(shell $(PKG_CONFIG) --libs undulab)
UL_LIBDIR := $(shell $(PKG_CONFIG) --variable=libdir undulab)
ifeq ($(UL_LIBS),)
$(error pkg-config finds no undulab: set PKG_CONFIG_PATH=PREFIX/lib/pkgconfig)
endif

PROGRAMS := $(O)/run_scene $(O)/sweep_key $(O)/two_engines

all: $(PROGRAMS)

$(O)/%: %.c
	@mkdir -p $(O)
	$(CC) -std=c11 $(CFLAGS) $(UL_CFLAGS) -o $@ $< $(UL_LIBS) -Wl,-rpath,$(UL_LIBDIR) -lm

clean:
	rm -f $(PROGRAMS)

.PHONY: all clean
