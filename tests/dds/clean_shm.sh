#!/bin/sh
# Fast DDS leaves /dev/shm/fastrtps_* and sem.fastrtps_* behind after kill -9; `fastdds shm clean` removes the
# ones no live process holds. Data-sharing segments (fast_datasharing_*) are removed when no process has them
# open. Safe while other tests run: files in use are kept.
fastdds shm clean >/dev/null 2>&1 || true
for f in /dev/shm/fast_datasharing_* /dev/shm/fastrtps_* /dev/shm/sem.fastrtps_*; do
  [ -e "$f" ] || continue
  fuser -s "$f" 2>/dev/null || rm -f "$f"
done
exit 0
