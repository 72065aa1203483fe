"""--engine ray: an address where no cluster answers fails in seconds."""
from __future__ import annotations

import time

import pytest

from bcfe_tools.errors import RunError
from bcfe_tools.parallel import parallel_map

pytest.importorskip("ray")


@pytest.mark.parametrize("address", ["127.0.0.1:1", "ray://127.0.0.1:1", "nohost.invalid:6379", "10.0.0.5"])
def test_unreachable_or_malformed_address_fails_in_seconds(address):
    """`--address 127.0.0.1:1` retried for minutes."""
    t0 = time.perf_counter()
    with pytest.raises(RunError, match="--address"):
        parallel_map(abs, [-1, -2], workers=1, engine="ray", address=address)
    assert time.perf_counter() - t0 < 30

