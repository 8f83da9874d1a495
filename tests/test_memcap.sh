#!/bin/sh
# Memory the input can justify, under a capped address space: build/test_memcap
# (the plain build: ASan reserves terabytes of virtual memory) with the default
# allocator, so that a reader or dvr_scene_create that reached for gigabytes
# would meet the system's limit instead of the test allocator's cap.
# usage: sh tests/test_memcap.sh [build-dir]   (DVR_MEMCAP_KB: the cap, 200000)
B=${1:-build}
CAP=${DVR_MEMCAP_KB:-200000}
if ! ( ulimit -v "$CAP" ) 2>/dev/null; then
    echo "test_memcap.sh: this shell cannot cap the address space (ulimit -v)"
    echo "0 passed, 1 failed"
    exit 1
fi
ulimit -v "$CAP"
echo "address space capped at $CAP KB"
exec "$B/test_memcap" --malloc
