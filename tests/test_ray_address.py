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



def _negated(x):
    return -x


def _join_without_the_token(_) -> tuple[str, int, str]:
    """Inside a job of the local instance: a client with Ray's auth variables removed (someone
    else on the network) tries to join its GCS → (the instance's auth mode, exit code, stderr)."""
    import os
    import subprocess
    import sys

    import ray

    gcs = ray.get_runtime_context().gcs_address
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_AUTH")}
    env["RAY_AUTH_TOKEN_PATH"] = os.devnull + "-none"  # not the default ~/.ray/auth_token either
    env["RAY_AUTH_MODE"] = "token"
    env["RAY_AUTH_TOKEN"] = "0" * 64
    r = subprocess.run([sys.executable, "-c", f"import ray; ray.init(address={gcs!r}); print('JOINED')"],
                       env=env, capture_output=True, text=True, timeout=120)
    return os.environ.get("RAY_AUTH_MODE", ""), r.returncode, r.stdout + r.stderr


def test_the_local_instance_refuses_a_client_without_its_token(one_ray_instance):
    """Ray's gRPC servers listen on every interface; the local instance `--engine ray` starts
    must refuse whoever reaches its ports without the process's random token — and a second
    local instance in the same process must work (Ray keeps the token it first used in a
    process: a fresh token per instance made the second one's own GCS refuse it)."""
    import os
    import sys

    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import tests/
    if not os.environ.get("RAY_AUTH_MODE"):
        [(mode, rc, out)] = parallel_map(_join_without_the_token, [0], workers=1, engine="ray")
        assert mode == "token"
        assert rc != 0 and "JOINED" not in out
        assert "InvalidAuthToken" in out or "uthentication" in out
    token = os.environ.get("RAY_AUTH_TOKEN")
    assert parallel_map(_negated, [-3, -4], workers=2, engine="ray") == [3, 4]  # a second instance, same process
    assert os.environ.get("RAY_AUTH_TOKEN") == token
