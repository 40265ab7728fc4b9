"""The services, each a process of its own: ``python -m services.<name>``.

Parallelism comes from the services running side by side, as BIRON's modules did, not
from thread pools inside them.  A BLAS or OpenMP pool sized to the machine in every
process only spins against the other processes on a robot's few cores (on 2 cores the
simulated sensors took most of both with numpy's default pool, and the OAS's work on an
image slowed down several times beside them).  So, unless the
environment says otherwise, every native pool gets one thread; this package is imported
before any service module, so it is set before anything loads those libraries.
"""

import os

for _pool in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_pool, "1")
