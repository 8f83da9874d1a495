# dvr - build, test, demo, bench. Plain GNU make; every knob is a variable:
#   make CC=clang   make CFLAGS="-O3 -march=native"   make LDFLAGS=-static
CC       ?= cc
CXX      ?= c++
CFLAGS   ?= -O2 -g
LDFLAGS  ?=
STB_DIR  ?= /usr/include/stb
DVR_CFLAGS = -std=c99 -Wall -Wextra -Wpedantic -D_POSIX_C_SOURCE=200809L
LDLIBS   = -lm -lpthread
# float-cast-overflow: gcc's -fsanitize=undefined leaves out float-to-int overflow (clang's has it)
SAN_FLAGS = -O1 -g -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=undefined,float-cast-overflow
B        = build

TESTS    = test_render test_unstructured test_overlap test_threads test_kdtree test_plot3d test_reference test_vs_reference test_make_overset test_stability test_readers test_integrate test_preview test_locale test_update test_alloc test_memcap test_presets
TOOLS    = $(B)/dvr $(B)/make_overset
EXAMPLES = $(B)/01_cube $(B)/02_plot3d $(B)/03_overset $(B)/04_tetra $(B)/05_preview $(B)/06_insitu
# The Fortran module and its examples, built when there is a Fortran compiler (make's own
# default FC, f77, is taken to mean gfortran).
ifeq ($(origin FC),default)
FC = gfortran
endif
FFLAGS  ?= -O2 -g
DVR_FFLAGS = -std=f2008 -Wall -Wextra
HAVE_FC := $(shell command -v $(FC) >/dev/null 2>&1 && echo yes)
# MPI (tools/dvr_mpi.h): its test, build/dvr_mpi and the MPI example, built when there is an MPI
# compiler; with a Fortran one too, the Fortran module of dvr_mpi.h and its test.
MPICC   ?= mpicc
MPIFC   ?= mpifort
HAVE_MPI := $(shell command -v $(MPICC) >/dev/null 2>&1 && echo yes)
HAVE_MPIFC := $(shell command -v $(MPIFC) >/dev/null 2>&1 && echo yes)
FORTRAN = $(B)/07_fortran $(B)/08_fortran_insitu $(B)/fortran/layout_f $(B)/fortran/layout_c $(B)/fortran/errors

# Fuzzing (tests/fuzz/): one libFuzzer harness per input surface. A new harness is one file,
# tests/fuzz/fuzz_NAME.c, and NAME in this list; its seeds go in tests/fuzz/corpus/NAME/.
FUZZERS = plot3d vtk tet_off off ugrid tf preset cli scene
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_DEPS = tests/fuzz/fuzz.h tests/fuzz/fuzz_mesh.h $(HDR) tools/dvr_io.h tools/dvr_render.c tools/demo_scene.h
FUZZ_INC = -I. -Itools -Itests/fuzz -I$(dir $(STB_DIR))
FUZZ_REPLAYS = $(addprefix $(B)/asan/fuzz_,$(FUZZERS))
FUZZ_RUNS = $(foreach f,$(FUZZERS),"$(B)/asan/fuzz_$(f) tests/fuzz/corpus/$(f)")

.PHONY: all test test-asan check-header demo bench chart pictures clean stb mutants fortran soak fuzz corpus
all: $(TOOLS) $(EXAMPLES) $(B)/dvr_bench $(B)/dvr_accuracy $(addprefix $(B)/,$(TESTS)) check-header $(if $(HAVE_FC),$(FORTRAN)) $(if $(HAVE_MPI),$(B)/test_mpi $(B)/dvr_mpi $(B)/09_mpi_insitu) $(if $(and $(HAVE_MPIFC),$(HAVE_FC)),$(B)/fortran/test_mpi_f)
fortran: $(FORTRAN)

$(B):
	@mkdir -p $(B) $(B)/asan

# stb_image_write.h (Debian: libstb-dev) is used by the tools and examples
# only; dvr.h needs no third-party header.
stb: $(STB_DIR)/stb_image_write.h
$(STB_DIR)/stb_image_write.h:
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  echo "installing libstb-dev (stb_image_write.h)"; \
	  (apt-get install -y -qq libstb-dev || (apt-get update -qq && apt-get install -y -qq libstb-dev)) >/dev/null; \
	else echo "dvr: stb_image_write.h not found in $(STB_DIR): run 'sudo apt-get install libstb-dev' or set STB_DIR=..."; exit 1; fi

HDR = dvr.h

$(B)/dvr: tools/dvr_render.c tools/demo_scene.h tools/dvr_io.h $(HDR) | $(B) stb
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -I. -I$(dir $(STB_DIR)) $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/make_overset: tools/make_overset.c tools/make_overset.h $(HDR) | $(B)
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -I. $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/%: examples/%.c $(HDR) tools/dvr_io.h examples/insitu_flow.h | $(B) stb
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -I. -I$(dir $(STB_DIR)) -isystem $(STB_DIR) $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/dvr_mpi: tools/dvr_render.c tools/demo_scene.h tools/dvr_io.h tools/dvr_mpi.h $(HDR) | $(B) stb
	$(MPICC) $(DVR_CFLAGS) $(CFLAGS) -DDVR_CLI_MPI -I. -I$(dir $(STB_DIR)) -Itools $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/09_mpi_insitu: examples/09_mpi_insitu.c examples/insitu_flow.h tools/dvr_mpi.h $(HDR) | $(B) stb
	$(MPICC) $(DVR_CFLAGS) $(CFLAGS) -I. -isystem $(STB_DIR) $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/fortran/dvr_mpi_c.o: $(HDR) tools/dvr_mpi.h | $(B) stb
	@mkdir -p $(B)/fortran
	printf '#include "dvr.h"\n#include "tools/dvr_mpi.h"\n' > $(B)/fortran/dvr_mpi_c.c
	$(MPICC) $(DVR_CFLAGS) $(CFLAGS) -DDVR_IMPLEMENTATION -DDVR_PNG -isystem $(STB_DIR) -I. -c $(B)/fortran/dvr_mpi_c.c -o $@
$(B)/fortran/dvr_mpi.o: tools/dvr_mpi.f90 $(B)/fortran/dvr.o
	$(MPIFC) $(DVR_FFLAGS) $(FFLAGS) -J$(B)/fortran -I$(B)/fortran -c $< -o $@
$(B)/fortran/test_mpi_f: tests/fortran/mpi.f90 $(B)/fortran/dvr.o $(B)/fortran/dvr_mpi.o $(B)/fortran/dvr_mpi_c.o
	$(MPIFC) -O2 -g -Wall -I$(B)/fortran $< $(B)/fortran/dvr.o $(B)/fortran/dvr_mpi.o $(B)/fortran/dvr_mpi_c.o -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/test_mpi: tests/test_mpi.c tests/test.h $(HDR) tools/dvr_mpi.h tools/dvr_io.h | $(B)
	$(MPICC) $(DVR_CFLAGS) $(CFLAGS) -I. $< -o $@ $(LDFLAGS) $(LDLIBS)
$(B)/asan/test_mpi: tests/test_mpi.c tests/test.h $(HDR) tools/dvr_mpi.h tools/dvr_io.h | $(B)
	$(MPICC) $(DVR_CFLAGS) $(SAN_FLAGS) -I. $< -o $@ $(LDFLAGS) $(LDLIBS)

# Fortran: dvr.h compiled once as C (with its PNG writer), the module, then each program.
$(B)/fortran/dvr_c.o: $(HDR) | $(B) stb
	@mkdir -p $(B)/fortran
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -DDVR_IMPLEMENTATION -DDVR_PNG -isystem $(STB_DIR) -c -x c dvr.h -o $@
$(B)/fortran/dvr.o: tools/dvr.f90 | $(B)
	@mkdir -p $(B)/fortran
	$(FC) $(DVR_FFLAGS) $(FFLAGS) -J$(B)/fortran -c $< -o $@
FORTRAN_LIB = $(B)/fortran/dvr.o $(B)/fortran/dvr_c.o
$(B)/%: examples/%.f90 $(FORTRAN_LIB)
	$(FC) $(DVR_FFLAGS) $(FFLAGS) -I$(B)/fortran $< $(FORTRAN_LIB) -o $@ $(LDFLAGS) $(LDLIBS)
$(B)/fortran/%: tests/fortran/%.f90 $(FORTRAN_LIB)
	$(FC) $(DVR_FFLAGS) $(FFLAGS) -I$(B)/fortran $< $(FORTRAN_LIB) -o $@ $(LDFLAGS) $(LDLIBS)
$(B)/fortran/layout_c: tests/fortran/layout.c $(HDR) | $(B)
	@mkdir -p $(B)/fortran
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -I. $< -o $@
$(B)/fortran/layout_f: tests/fortran/layout.f90 $(FORTRAN_LIB)
	$(FC) $(DVR_FFLAGS) $(FFLAGS) -I$(B)/fortran $< $(FORTRAN_LIB) -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/test_%: tests/test_%.c tests/test.h $(HDR) $(wildcard tests/*.h tools/*.h) | $(B) stb
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -I. -isystem $(STB_DIR) $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/asan/test_%: tests/test_%.c tests/test.h $(HDR) $(wildcard tests/*.h tools/*.h) | $(B) stb
	$(CC) $(DVR_CFLAGS) $(SAN_FLAGS) -I. -isystem $(STB_DIR) $< -o $@ $(LDFLAGS) $(LDLIBS)

# make soak: SOAK_RENDERS renders of random small scenes from 4 threads, cancelled at random
# (tests/soak.c), under ASan (LeakSanitizer) and plainly (resident memory); make test runs 300.
SOAK_RENDERS ?= 10000
soak: $(B)/soak $(B)/asan/soak
	@sh tests/run.sh "$(B)/asan/soak $(SOAK_RENDERS)" "$(B)/soak $(SOAK_RENDERS)"

$(B)/soak: tests/soak.c tests/test.h tests/alloc_count.h $(HDR) | $(B)
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -I. $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/asan/soak: tests/soak.c tests/test.h tests/alloc_count.h $(HDR) | $(B)
	$(CC) $(DVR_CFLAGS) $(SAN_FLAGS) -I. $< -o $@ $(LDFLAGS) $(LDLIBS)

# the threaded renderer (full and preview) under ThreadSanitizer
$(B)/tsan/test_%: tests/test_%.c tests/test.h $(HDR) | $(B) stb
	@mkdir -p $(B)/tsan
	$(CC) $(DVR_CFLAGS) -O1 -g -fsanitize=thread -I. -isystem $(STB_DIR) $< -o $@ $(LDFLAGS) $(LDLIBS)

# The header on its own: warnings are errors, C++ for the public part, and
# DVR_STATIC twice in one program.
check-header: | $(B)
	$(CC) $(DVR_CFLAGS) -Werror -fsyntax-only -x c dvr.h
	printf '#define DVR_IMPLEMENTATION\n#include "dvr.h"\nint main(void){return dvr_result_string(DVR_OK)[0] != 111;}\n' > $(B)/hdr_impl.c
	$(CC) $(DVR_CFLAGS) -Werror -I. $(B)/hdr_impl.c -o $(B)/hdr_impl $(LDLIBS) && $(B)/hdr_impl
	$(CC) $(DVR_CFLAGS) -Werror -DDVR_NO_THREADS -DDVR_NO_STDIO -I. $(B)/hdr_impl.c -o $(B)/hdr_nothreads -lm && $(B)/hdr_nothreads
	printf '#include "dvr.h"\nint f(void){ dvr_error e; dvr_scene *s = 0; return (int)dvr_scene_create(0, &s, &e); }\n' > $(B)/hdr_cxx.cc
	$(CXX) -std=c++11 -Wall -Wextra -Wpedantic -Werror -I. -fsyntax-only $(B)/hdr_cxx.cc
	printf '#define DVR_STATIC\n#define DVR_IMPLEMENTATION\n#include "dvr.h"\nconst char *g(void){return dvr_result_string(DVR_ERROR_IO);}\n' > $(B)/hdr_s1.c
	printf '#define DVR_STATIC\n#define DVR_IMPLEMENTATION\n#include "dvr.h"\n#include "dvr.h"\nconst char *g(void);\nint main(void){return strcmp(dvr_result_string(DVR_ERROR_IO), g()) != 0;}\n' > $(B)/hdr_s2.c
	$(CC) $(DVR_CFLAGS) -Werror -Wno-unused-function -I. $(B)/hdr_s1.c $(B)/hdr_s2.c -o $(B)/hdr_static $(LDLIBS) && $(B)/hdr_static
	@if command -v clang >/dev/null; then clang $(DVR_CFLAGS) -Werror -fsyntax-only -x c dvr.h && \
	  clang $(DVR_CFLAGS) -Werror -I. $(B)/hdr_impl.c -o $(B)/hdr_impl_clang $(LDLIBS) && echo "clang: header ok"; fi

# make test: every test, then every test again under ASan+UBSan, the
# threads and preview tests under TSan, every fuzz corpus replayed under
# ASan+UBSan, the command line, the memory caps, a short soak, and a check
# that every mutation of make mutants still applies to the code.
test: all $(addprefix $(B)/asan/,$(TESTS)) $(if $(HAVE_MPI),$(B)/asan/test_mpi) $(B)/soak $(B)/asan/soak $(B)/tsan/test_threads $(B)/tsan/test_preview $(B)/tsan/test_update $(FUZZ_REPLAYS)
	@sh tests/run.sh $(addprefix $(B)/,$(TESTS)) $(addprefix $(B)/asan/,$(TESTS)) $(B)/tsan/test_threads $(B)/tsan/test_preview $(B)/tsan/test_update $(FUZZ_RUNS) "sh tests/test_cli.sh $(B)/dvr" "sh tests/test_memcap.sh $(B)" "$(B)/soak 300" "$(B)/asan/soak 300" "sh tests/test_fortran.sh $(B)" "sh tests/test_mpi.sh $(B)" "python3 tests/mutants.py --check"

# the replay programs (gcc is enough): every seed through the harness under ASan and UBSan
$(B)/asan/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_DEPS) | $(B) stb
	$(CC) $(DVR_CFLAGS) $(SAN_FLAGS) -DDVR_FUZZ_REPLAY $(FUZZ_INC) $< -o $@ $(LDFLAGS) $(LDLIBS)
# libFuzzer's, and the replay with clang's source-based coverage (make fuzz)
$(B)/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_DEPS) | $(B) stb
	@mkdir -p $(B)/fuzz
	$(FUZZ_CC) $(DVR_CFLAGS) -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined $(FUZZ_INC) $< -o $@ $(LDLIBS)
$(B)/fuzz/cov/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_DEPS) | $(B) stb
	@mkdir -p $(B)/fuzz/cov
	$(FUZZ_CC) $(DVR_CFLAGS) -O0 -g -fprofile-instr-generate -fcoverage-mapping -DDVR_FUZZ_REPLAY $(FUZZ_INC) $< -o $@ $(LDLIBS)

# make fuzz: each harness for FUZZ_SECONDS, from its seeds (the grown corpus stays in
# build/fuzz/corpus/NAME, the findings go to build/fuzz/findings/), then a table of executions,
# executions per second, edges, line coverage and findings. FUZZERS="tf cli" runs some.
fuzz:
	@command -v $(FUZZ_CC) >/dev/null 2>&1 || { echo "make fuzz: '$(FUZZ_CC)' not found: the harnesses need clang with libFuzzer (Debian: apt-get install clang), or FUZZ_CC=..."; exit 1; }
	@$(MAKE) --no-print-directory $(addprefix $(B)/fuzz/fuzz_,$(FUZZERS)) $(addprefix $(B)/fuzz/cov/fuzz_,$(FUZZERS))
	@B=$(B) FUZZ_SECONDS=$(FUZZ_SECONDS) sh tests/fuzz/run.sh $(FUZZERS)

# make corpus: the seeds of tests/fuzz/corpus/ written again by the project's writers (the scene
# harness's seeds and every input that ever crashed are files kept there as they are)
corpus: $(B)/make_corpus
	$(B)/make_corpus tests/fuzz/corpus
$(B)/make_corpus: tests/fuzz/make_corpus.c tests/test_readers.c tests/p3d_write.h tools/demo_scene.h $(HDR) tools/dvr_io.h | $(B)
	$(CC) $(DVR_CFLAGS) -Wno-unused-function $(CFLAGS) -I. $< -o $@ $(LDFLAGS) $(LDLIBS)

# make mutants: small bugs put into dvr.h and tools/dvr_io.h one at a time,
# every suite rebuilt and run against each; each must be caught (the table:
# tests/mutants.md). Not part of make test: it takes about half an hour.
# MUTANTS="name ..." runs some (python3 tests/mutants.py --list names them).
mutants:
	python3 tests/mutants.py $(MUTANTS)

test-asan: $(addprefix $(B)/asan/,$(TESTS))
	@sh tests/run.sh $(addprefix $(B)/asan/,$(TESTS))

demo: $(B)/dvr
	$(B)/dvr --demo --out $(B)/demo.png
	@echo "demo image: $(B)/demo.png"

# The README's pictures (tools/pictures.py: the shared data sets, with their times and the
# default transfer function's survey, tools/bench/tf_survey.md) and the in-situ strip.
pictures: $(B)/dvr $(B)/make_overset $(B)/06_insitu $(B)/png_strip
	python3 tools/pictures.py --bin $(B)
	$(B)/06_insitu --move --steps 160 --every 40 --size 300 --frames $(B)/insitu_ >/dev/null
	$(B)/png_strip examples/insitu.png $(B)/insitu_0000.png $(B)/insitu_0001.png $(B)/insitu_0002.png $(B)/insitu_0003.png
	@echo "wrote examples/insitu.png"

$(B)/png_strip: tools/png_strip.c | $(B) stb
	$(CC) $(CFLAGS) -isystem $(STB_DIR) $< -o $@ -lm

# make bench: the paper's tables (tools/bench/results.md, .csv, summary.md,
# and the README's table), then the accuracy charts.
bench: $(B)/dvr_bench $(B)/dvr $(B)/06_insitu $(if $(HAVE_MPI),$(B)/dvr_mpi) chart
	$(B)/dvr_bench

# make chart: time against error for each segment rule, and the standard
# against the stable transform (tools/bench/accuracy.svg, transform.svg,
# accuracy.csv, accuracy.md).
chart: $(B)/dvr_accuracy
	$(B)/dvr_accuracy

$(B)/dvr_accuracy: tools/dvr_accuracy.c $(wildcard tools/*.h) $(HDR) | $(B)
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -O2 -I. -Itools $< -o $@ $(LDFLAGS) $(LDLIBS)

$(B)/dvr_bench: tools/dvr_bench.c tools/make_overset.h tools/demo_scene.h tools/dvr_io.h $(HDR) | $(B)
	$(CC) $(DVR_CFLAGS) $(CFLAGS) -O2 -Wno-format-truncation -I. -Itools $< -o $@ $(LDFLAGS) $(LDLIBS)

clean:
	rm -rf $(B)
