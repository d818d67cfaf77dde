"""One BLAS thread for this folder: its matrices are small (at most 100 x 1681 dense),
where threads only add overhead, and on a loaded machine OpenBLAS's spinning threads
made the folder five times slower (measured: 120 s against 23 s)."""

import pytest
from threadpoolctl import threadpool_limits


@pytest.fixture(autouse=True, scope="module")
def _one_blas_thread():
    with threadpool_limits(limits=1, user_api="blas"):
        yield
