"""A connection to a Ray cluster, for the Ray backend (ray_backend.py) and
the experiment's run tasks (experiment/ray_tasks.py).

  connect("auto")                  # address as ray.init(); or "host:port", "ray://head:10001"
  cluster_cpus()                   # the cluster's CPUs

The connection ships this package (frog_addon/) to the cluster: Ray's
runtime_env `py_modules`, job-level, so every actor and task imports the
driver's frog_addon (runtime_environment).

Sharp edges:

- Ray is optional (`ray[client]==2.60.0`, pinned in requirements/bpy45.txt and
  bpy53.txt); this module imports it, nothing else in the core does (the
  others take `ray` from here). The Blender extension does not bundle it.
- numpy and mujoco-core must be installed on every node, the same versions
  as on the driver (the same requirements file): only this package is shipped.
- Ray itself ends a driver that has lost the cluster's head for 60 s
  (`gcs_rpc_server_reconnect_timeout_s`), and any Ray call that needs the head
  (`ray.kill`, `ray.shutdown`) blocks until then. So after
  ray_backend.ClusterLostError do not call into Ray: the command line prints
  its message and leaves with os._exit (cli/evolve.py).
- Clusters made by `ray start` (Ray >= 2.59) use token authentication: the
  driver needs RAY_AUTH_MODE=token and the cluster's token (docs/ray.md).
- A Ray that `connect` starts on this machine runs in Ray's one-machine mode:
  every socket on loopback (docs/ray.md). A cluster it joins keeps its own
  setting (examples/ray_cluster.sh starts its cluster and the driver in it).
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from pathlib import Path

try:
    import ray
    import ray.exceptions
    from ray._private import ray_constants, services
except ImportError:  # the local backend needs no Ray
    ray = None

# What Ray uploads for the actors and tasks: the core package, frog_addon/
# (this module's package's parent), whichever subpackage this module is in.
PACKAGE_DIR = Path(__file__).resolve().parents[1]
INSTALL_HINT = (
    "Ray is not installed for this Python ({python}); the Ray backend needs "
    "ray[client]==2.60.0: run `make setup` (requirements/bpy45.txt, bpy53.txt) or "
    "`pip install 'ray[client]==2.60.0'`, or use --backend local"
)
# Faults of an actor or its node, as opposed to an exception in our own code
# (RayTaskError), which would happen again on any actor.
ACTOR_FAULTS = (
    ()
    if ray is None
    else (
        ray.exceptions.RayActorError,
        ray.exceptions.WorkerCrashedError,
        ray.exceptions.ObjectLostError,
        ray.exceptions.NodeDiedError,
    )
)


class RayBackendError(Exception):
    """The Ray backend cannot go on as set up; the message says what to change."""


def require_ray():
    if ray is None:
        raise RayBackendError(INSTALL_HINT.format(python=sys.version.split()[0]))
    return ray


def connect(address: str | None = None, num_cpus: int | None = None) -> None:
    """Connect this process to a Ray cluster, once (later calls reuse the connection).

    address: None (what `ray.init()` does: $RAY_ADDRESS, else the cluster
    last started on this machine, else a new Ray instance on this machine that
    ends with this process), "auto" (an existing cluster only: $RAY_ADDRESS or
    the one `ray start` made on this machine), "host:port" (a cluster's head,
    from a node of the cluster), "ray://host:port" (Ray Client, from anywhere
    that reaches the head's client port, 10001 by default) or "local" (always
    a new private Ray on this machine with num_cpus cores: for a try-out, not
    a cluster).

    The connection ships this package to the cluster (job-level runtime_env:
    Ray uploads a local folder only there), so a process that called
    ray.init itself must pass `runtime_env=runtime_environment()` too.
    """
    require_ray()
    if ray.is_initialized():
        return
    try:
        with _one_machine_mode(_starts_a_ray(address)):
            if address == "local":
                ray.init(address="local", num_cpus=num_cpus, include_dashboard=False,
                         runtime_env=runtime_environment())
            elif address is None:
                # the dashboard setting applies only where this starts a new instance
                ray.init(include_dashboard=False, runtime_env=runtime_environment())
            else:
                ray.init(address=address, runtime_env=runtime_environment())
    except (ConnectionError, RuntimeError, ValueError) as error:
        if _caused_by(error, ray.exceptions.AuthenticationError):
            raise RayBackendError(
                f"the Ray cluster at {address_label(address)} refused the connection (token "
                "authentication, the default of `ray start` since Ray 2.59): start this command "
                "with RAY_AUTH_MODE=token in its environment and the cluster's token in "
                "~/.ray/auth_token, RAY_AUTH_TOKEN or RAY_AUTH_TOKEN_PATH (Ray reads them when "
                "it is imported); see docs/ray.md"
            ) from None
        raise RayBackendError(
            f"cannot connect to a Ray cluster at {address_label(address)}: "
            f"{str(error).rstrip('.')}. Start one with `ray start --head --port 6379` "
            "(docs/ray.md), or give --address host:port or --address ray://host:10001, or leave "
            "out --address (a new Ray on this machine when none runs, as ray.init() does), or "
            "use --backend local"
        ) from None


# Ray's one-machine mode (its default on macOS and Windows): the node's address
# is 127.0.0.1, so every server of a Ray this process starts (GCS, raylet,
# object manager, agents, workers) and this driver's own binds to loopback. On
# Linux Ray otherwise replaces 127.0.0.1 by the machine's network address and
# listens on all interfaces (tests/core/test_ray_loopback.py).
ONE_MACHINE_MODE_VARIABLE = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _starts_a_ray(address: str | None) -> bool:
    """Whether ray.init(address) starts a new Ray on this machine (rather
    than joining a cluster, which is left as it was started: a driver in the
    one-machine mode could not join a node on the network address)."""
    if address == "local":
        return True
    if address is not None:
        return False
    try:
        return services.canonicalize_bootstrap_address(None) is None
    except (ConnectionError, ValueError):
        return False  # ray.init says what is wrong


@contextmanager
def _one_machine_mode(on: bool):
    """Ray's one-machine mode for this process's ray.init (Ray reads the
    setting when imported: its constant here) and the Ray processes it starts
    (the environment variable); both are put back afterwards, so that a later
    connection to a real cluster is not confined to loopback."""
    if not on:
        yield
        return
    saved_constant = ray_constants.ENABLE_RAY_CLUSTER
    saved_variable = os.environ.get(ONE_MACHINE_MODE_VARIABLE)
    ray_constants.ENABLE_RAY_CLUSTER = False
    os.environ[ONE_MACHINE_MODE_VARIABLE] = "0"
    try:
        yield
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = saved_constant
        if saved_variable is None:
            os.environ.pop(ONE_MACHINE_MODE_VARIABLE, None)
        else:
            os.environ[ONE_MACHINE_MODE_VARIABLE] = saved_variable


def address_label(address: str | None) -> str:
    """How messages name where the cluster is."""
    return "the address ray.init() finds" if address is None else repr(address)


def _caused_by(error: BaseException, kind: type) -> bool:
    while error is not None:
        if isinstance(error, kind):
            return True
        error = error.__cause__ or error.__context__
    return False


def cluster_cpus() -> int:
    return int(require_ray().cluster_resources().get("CPU", 0))


def runtime_environment() -> dict:
    """What the actors and tasks run with: this package, uploaded by Ray."""
    return {"py_modules": [str(PACKAGE_DIR)]}

