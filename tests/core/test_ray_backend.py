"""The Ray backend on a loopback cluster: same fitnesses as the local backend,
an actor killed mid-generation, a cluster that goes away, the command line.

One cluster (`ray start --head` on 127.0.0.1, 2 CPUs) serves the module; the
last test, the lost cluster, kills it. Each cluster runs in its own
process group, which is killed at the end (never `ray stop`, which would stop
every Ray on the machine). The test clusters run without token authentication
(RAY_AUTH_MODE=disabled): Ray reads the mode when it is imported, which in
this process happens at collection. They listen on loopback only, in Ray's
one-machine mode (RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0, as
examples/ray_cluster.sh; test_ray_loopback.py checks the sockets): without a
token, a local user could reach them while the tests run, nobody else.
Both venvs' requirements pin Ray, so these tests run on both Blender lines.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

# Both venvs' requirements pin Ray: a missing Ray is a broken set-up (run
# `make setup`), so the import fails this module instead of skipping it.
import ray
from frogs import assert_same_run, comparable, short_frog, small_run
from ray._private import ray_constants

from frog_addon.evolve.run import EvolutionRun
from frog_addon.evolve.run_folder import CHECKPOINT_FILE
from frog_addon.evolve.run_settings import RunSettings
from frog_addon.model.spec import save_spec
from frog_addon.sim import mjcf
from frog_addon.sim.evaluation import BatchEvaluator
from frog_addon.sim.ray_backend import RayBackend, chunk_bounds
from frog_addon.sim.ray_cluster import connect, runtime_environment

REPO_ROOT = Path(__file__).resolve().parents[2]
SMALL = small_run(generations=3, seed=5, trials_per_neuron=3)




def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class LoopbackCluster:
    """`ray start --head --block` on 127.0.0.1 in its own process group."""

    def __init__(self, temp_dir: Path):
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.env = dict(os.environ, RAY_AUTH_MODE="disabled",
                        RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0")
        ray_cli = Path(sys.executable).parent / "ray"
        self.process = subprocess.Popen(
            [str(ray_cli), "start", "--head", "--block", "--port", str(self.port),
             "--node-ip-address", "127.0.0.1", "--num-cpus", "2",
             "--ray-client-server-port", str(free_port()), "--include-dashboard", "false",
             "--disable-usage-stats", "--temp-dir", str(temp_dir)],
            env=self.env, start_new_session=True, text=True,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        )
        lines = []
        for line in self.process.stdout:
            lines.append(line)
            if "Ray runtime started" in line:
                break
        else:
            self.kill()
            pytest.fail("`ray start --head` did not start:\n" + "".join(lines))

    def kill(self) -> None:
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    cluster = LoopbackCluster(tmp_path_factory.mktemp("ray"))
    # this process joins it in the same mode (Ray read the variable at import,
    # into this constant), else Ray resolves 127.0.0.1 to the network address
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(ray_constants, "ENABLE_RAY_CLUSTER", False)
        try:
            connect(cluster.address)
            yield cluster
        finally:
            ray.shutdown()
            cluster.kill()


@pytest.fixture(scope="module")
def frog():
    spec = short_frog()
    return spec, mjcf.build_model(spec, "skeleton")


def random_genomes(evaluator, n, n_hidden=4, seed=1):
    shape = evaluator.network_shape(n_hidden)
    return np.random.default_rng(seed).uniform(-6, 6, (n, n_hidden, shape.genome_length))


def assert_same_result(a, b):
    np.testing.assert_array_equal(a.fitness, b.fitness)
    np.testing.assert_array_equal(a.diverged, b.diverged)
    assert a.messages == b.messages
    assert a.control_steps == b.control_steps


def same_result(a, b) -> bool:
    try:
        assert_same_result(a, b)
    except AssertionError:
        return False
    return True


# This machine (a nested virtual machine) very rarely, under heavy load, has
# a batch give one genome a fitness one ulp off the usual, on every call of
# that batch; fresh batches give the usual bits (docs/engine.md,
# "Bit-identity"). So a mismatch between the backends is checked again on
# fresh evaluators on both sides: a difference the backends make (chunking,
# threads, shipping) recurs on every attempt and fails; a transient one does
# not, and is reported as a warning.
COMPARISON_ATTEMPTS = 3


def assert_same_on_some_attempt(remote_result, local_evaluate, fresh_remote_evaluate):
    """remote_result against local_evaluate(); each further attempt compares
    fresh_remote_evaluate() with local_evaluate(), up to COMPARISON_ATTEMPTS
    in all. Both callables must use new evaluators."""
    local_result = local_evaluate()
    for attempt in range(1, COMPARISON_ATTEMPTS):
        if same_result(remote_result, local_result):
            return
        warnings.warn(
            f"attempt {attempt}: the backends differed (fitness "
            f"{remote_result.fitness.tolist()} against {local_result.fitness.tolist()}); "
            "comparing fresh evaluators",
            stacklevel=2,
        )
        remote_result, local_result = fresh_remote_evaluate(), local_evaluate()
    assert_same_result(remote_result, local_result)


def fresh_local(compiled, genomes):
    return lambda: BatchEvaluator(compiled, symmetric=True, nthread=2).evaluate(genomes)


def fresh_remote(cluster, spec, compiled, genomes, **backend_options):
    def evaluate():
        remote = RayBackend(cluster.address, **backend_options).make_evaluator(
            spec, compiled, True, 0)
        try:
            return remote.evaluate(genomes)
        finally:
            remote.close()
    return evaluate


def test_a_difference_on_every_attempt_fails_the_comparison():
    from frog_addon.sim.evaluation import EvaluationResult

    def result(fitness):
        return EvaluationResult(np.array(fitness), np.array([False]), (), 30)

    usual, off = result([147.6403784965251]), result([147.64037849652513])
    with pytest.warns(UserWarning), pytest.raises(AssertionError):  # always different
        assert_same_on_some_attempt(off, lambda: usual, lambda: off)
    later = iter([usual])
    with pytest.warns(UserWarning, match="attempt 1: the backends differed"):
        assert_same_on_some_attempt(off, lambda: usual, lambda: next(later))


def test_ray_is_the_version_the_requirements_pin():
    assert ray.__version__ == "2.60.0"


def test_chunk_bounds_cover_every_network_once():
    assert chunk_bounds(10, 4) == [(0, 4), (4, 8), (8, 10)]
    assert chunk_bounds(3, 5) == [(0, 3)]
    with pytest.raises(ValueError, match="chunk_size"):
        chunk_bounds(3, 0)


def test_backend_refuses_a_timeout_ray_would_beat():
    # Ray ends a driver cut off from the head for 60 s: we must notice first.
    with pytest.raises(ValueError, match="actor_start_timeout_s"):
        RayBackend(actor_start_timeout_s=60)


def test_ray_options_need_the_ray_backend(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "frog_addon", "evolve", "--preset", "paper", "--out",
         str(tmp_path / "x"), "--chunk-size", "10"],
        cwd=REPO_ROOT, capture_output=True, text=True,
    )
    assert result.returncode == 2
    assert "--chunk-size only apply to --backend ray" in result.stderr
    assert not (tmp_path / "x").exists()


def test_the_workers_have_the_package_ray_ships(cluster):
    """connect() ships frog_addon/ (runtime_environment), whichever subpackage
    holds the connection: a worker finds a copy of it on its path besides this
    checkout (which a node of a real cluster lacks)."""
    package = REPO_ROOT / "frog_addon"
    assert runtime_environment() == {"py_modules": [str(package)]}

    def packages_on_path():  # nested, so Ray ships it by value
        import sys

        found = {}
        for entry in map(Path, sys.path):
            if (entry / "frog_addon" / "__init__.py").is_file():
                folder = entry / "frog_addon"
                found[str(folder)] = sorted(p.relative_to(folder).as_posix()
                                            for p in folder.rglob("*.py"))
        return found

    found = ray.get(ray.remote(packages_on_path).remote())
    modules = sorted(p.relative_to(package).as_posix() for p in package.rglob("*.py"))
    shipped = {folder: listing for folder, listing in found.items() if Path(folder) != package}
    assert list(shipped.values()) == [modules], found


def test_same_fitnesses_as_the_local_backend(cluster, frog):
    spec, compiled = frog
    local = BatchEvaluator(compiled, symmetric=True, nthread=2)
    genomes = random_genomes(local, 10)
    remote = RayBackend(cluster.address).make_evaluator(spec, compiled, True, 0)
    try:
        assert remote.n_actors == 2
        for _ in range(2):  # the second generation reuses the actors and their batches
            assert_same_on_some_attempt(
                remote.evaluate(genomes),
                fresh_local(compiled, genomes),
                fresh_remote(cluster, spec, compiled, genomes),
            )
        assert remote.statistics.actors_started == 2
        assert remote.statistics.chunks == 2 * 2  # one chunk per actor
    finally:
        remote.close()


def test_an_actor_killed_mid_generation_has_its_chunk_rerun(cluster, frog):
    spec, compiled = frog
    local = BatchEvaluator(compiled, symmetric=True, nthread=2)
    genomes = random_genomes(local, 11, seed=2)  # chunks 3, 3, 3, 2: the last one shorter
    remote = RayBackend(cluster.address, chunk_size=3).make_evaluator(spec, compiled, True, 0)
    remote.wait_for_actors()  # both idle, so both get a chunk at once below
    killed = []

    def kill_one_actor_once():
        # polled right after the first chunks went out to both actors
        if not killed:
            killed.append(remote.actor_handles()[0])
            ray.kill(killed[0])
        return False

    try:
        result = remote.evaluate(genomes, should_stop=kill_one_actor_once)
        assert killed
        assert remote.statistics.chunk_retries == 1
        assert remote.statistics.actors_replaced == 1
        assert_same_on_some_attempt(
            result,
            fresh_local(compiled, genomes),
            fresh_remote(cluster, spec, compiled, genomes, chunk_size=3),
        )
    finally:
        remote.close()


def test_actors_on_other_software_are_refused(cluster, frog, monkeypatch):
    import frog_addon.sim.ray_backend as ray_backend
    from frog_addon.sim.ray_cluster import RayBackendError

    spec, compiled = frog
    real = ray_backend.software_versions()
    # the driver pretends to run another numpy; the actors report the real one
    monkeypatch.setattr(ray_backend, "software_versions", lambda: {**real, "numpy": "0.0"})
    remote = RayBackend(cluster.address).make_evaluator(spec, compiled, True, 0)
    try:
        with pytest.raises(RayBackendError, match="same requirements file on every node"):
            remote.evaluate(random_genomes(remote, 2))
    finally:
        remote.close()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    run = EvolutionRun.create(tmp_path_factory.mktemp("local") / "run", short_frog(), SMALL,
                              nthread=2)
    assert run.run().state == "finished"
    return run


def test_evolution_on_ray_with_a_crashed_actor_equals_the_local_run(
    cluster, tmp_path, local_run
):
    backend = RayBackend(cluster.address, chunk_size=3)
    run = EvolutionRun.create(tmp_path / "run", short_frog(), SMALL, backend=backend)
    evaluator, evaluate = run.evaluator, run.evaluator.evaluate
    crashed = []

    def evaluate_crashing_an_actor_in_generation_2(genomes, n_hidden=None, should_stop=None):
        def crash_then_poll():
            if run.optimizer.generation == 1 and not crashed:
                pid = next(info["pid"] for info in evaluator.actor_info if info)
                os.kill(pid, signal.SIGKILL)  # as a segfault or the OOM killer would
                crashed.append(pid)
            return should_stop()

        return evaluate(genomes, n_hidden, should_stop=crash_then_poll)

    run.evaluator.evaluate = evaluate_crashing_an_actor_in_generation_2
    try:
        assert run.run().state == "finished"
    finally:
        evaluator.close()
    assert crashed and evaluator.statistics.chunk_retries >= 1
    assert_same_run(run, local_run)


def test_a_cosyne_run_on_ray_equals_the_local_cosyne_run(cluster, tmp_path):
    settings = RunSettings(**{**SMALL.__dict__, "algorithm": "cosyne", "generations": 2})
    local = EvolutionRun.create(tmp_path / "local", short_frog(), settings, nthread=2)
    assert local.run().state == "finished"

    def evolve_on_ray(folder):
        run = EvolutionRun.create(folder, short_frog(), settings,
                                  backend=RayBackend(cluster.address, chunk_size=7))
        try:
            assert run.run().state == "finished"
        finally:
            run.evaluator.close()
        return run, ""

    assert_equals_local_run_on_some_attempt(evolve_on_ray, local, tmp_path)


def evolve_on_ray_without_address(tmp_path, env):
    """`evolve --backend ray` with no --address, in a fresh process whose Ray
    looks for clusters in its own temp dir (so no other cluster on this
    machine is found): the run, resumed, and the command's stderr."""
    tmp_path.mkdir()
    spec_path = tmp_path / "frog.json"
    save_spec(short_frog(), spec_path)
    folder = tmp_path / "run"
    ray_temp = Path(tempfile.mkdtemp(prefix="ray", dir="/tmp"))  # short: Ray's sockets are in it
    try:
        result = subprocess.run(
            evolve_command(spec_path, folder, "--generations", str(SMALL.generations),
                           "--backend", "ray"),
            cwd=REPO_ROOT, capture_output=True, text=True,
            env={**env, "RAY_TMPDIR": str(ray_temp)},
        )
    finally:
        shutil.rmtree(ray_temp, ignore_errors=True)
    assert result.returncode == 0, result.stdout + result.stderr
    return EvolutionRun.resume(folder, nthread=1), result.stderr


def assert_equals_local_run_on_some_attempt(evolve, local_run, tmp_path):
    """evolve(folder) against the local run; a mismatch is checked once more in
    a fresh process (a difference the backend makes recurs; see
    COMPARISON_ATTEMPTS)."""
    run, stderr = evolve(tmp_path / "first")
    try:
        assert_same_run(run, local_run)
        return stderr
    except AssertionError as mismatch:
        warnings.warn(f"attempt 1: the run differed ({mismatch}); checking again in a fresh "
                      "process", stacklevel=1)
    run, stderr = evolve(tmp_path / "second")
    assert_same_run(run, local_run)
    return stderr


def test_ray_backend_without_an_address_starts_a_local_ray_as_ray_init_does(
    tmp_path, local_run
):
    """No --address and no cluster to find: a new Ray on this machine for the
    command, as `ray.init()` does; the result is the local backend's."""
    env = dict(os.environ, RAY_AUTH_MODE="disabled")
    env.pop("RAY_ADDRESS", None)
    stderr = assert_equals_local_run_on_some_attempt(
        lambda folder: evolve_on_ray_without_address(folder, env), local_run, tmp_path)
    assert "Started a local Ray instance." in stderr


def test_ray_backend_without_an_address_connects_to_ray_address(cluster, tmp_path, local_run):
    """No --address but $RAY_ADDRESS set: that cluster, as `ray.init()` does."""
    env = dict(cluster.env, RAY_ADDRESS=cluster.address)
    stderr = assert_equals_local_run_on_some_attempt(
        lambda folder: evolve_on_ray_without_address(folder, env), local_run, tmp_path)
    assert f"Using address {cluster.address} set in the environment variable RAY_ADDRESS" in stderr
    assert "Connected to Ray cluster." in stderr
    assert "Started a local Ray instance." not in stderr


def evolve_command(spec_path, out, *extra):
    return [
        sys.executable, "-m", "frog_addon", "evolve", "--spec", str(spec_path), "--mode",
        "skeleton", "--hidden", "4", "--subpop-size", "4", "--trials", "3", "--stagnation", "2",
        "--seed", "5", "--no-replay", "--out", str(out), *extra,
    ]


def read_checkpoint(folder):
    document = json.loads((folder / CHECKPOINT_FILE).read_text())
    with np.load(folder / document["arrays"], allow_pickle=False) as arrays:
        return document, {name: arrays[name] for name in arrays.files}


def tiny_compare_settings():
    from frog_addon.experiment.settings import CompareSettings

    return CompareSettings(
        seeds=(1,), generations=2, n_hidden=3, subpop_size=4, trials_per_neuron=2,
        episode_steps=20,
    )


def quiet(text):
    pass


@pytest.fixture(scope="module")
def local_comparison(tmp_path_factory):
    """The sequential local comparison every Ray comparison must equal (run once)."""
    from frog_addon.experiment.compare import Comparison

    comparison = Comparison(tmp_path_factory.mktemp("compare") / "local",
                            tiny_compare_settings(), log=quiet, nthread=2)
    return comparison, comparison.run().rows


def untimed(rows):
    return [{k: v for k, v in vars(row).items() if k != "evolution_s"} for row in rows]


def assert_same_comparison(comparison, rows, local_comparison):
    local, rows_local = local_comparison
    assert [row.mode for row in rows] == ["skeleton", "muscle"]
    assert untimed(rows) == untimed(rows_local)
    for mode in comparison.settings.modes:
        document, arrays = read_checkpoint(comparison.run_folder(mode, 1))
        expected_document, expected_arrays = read_checkpoint(local.run_folder(mode, 1))
        assert comparable(document["history"]) == comparable(expected_document["history"])
        assert document["optimizer"] == expected_document["optimizer"]
        for name in expected_arrays:
            np.testing.assert_array_equal(arrays[name], expected_arrays[name])


def test_compare_on_ray_gives_the_local_comparison(cluster, tmp_path, local_comparison):
    from frog_addon.experiment.compare import Comparison

    on_ray = Comparison(tmp_path / "ray", tiny_compare_settings(), log=quiet,
                        backend=RayBackend(cluster.address, chunk_size=3))
    assert_same_comparison(on_ray, on_ray.run().rows, local_comparison)


def kill_own_worker_once(run, marker):
    """on_generation for RayRunTasks: the task of `run` kills its own worker
    process after its first checkpointed generation, once (the marker file
    remembers it across the retry). Nested, so Ray ships it by value."""

    def on_generation(name, generation):
        if name == run and generation == 1 and not os.path.exists(marker):
            Path(marker).write_text(f"{os.getpid()}\n")
            os.kill(os.getpid(), signal.SIGKILL)  # as a segfault or the OOM killer would

    return on_generation


def test_compare_with_runs_as_tasks_gives_the_local_comparison_despite_a_killed_worker(
    cluster, tmp_path, local_comparison
):
    """Both runs at once as Ray tasks; the skeleton run's worker dies after
    generation 1 and Ray's retry resumes it from that checkpoint. The table,
    histories, ESP states and figures equal the sequential local comparison."""
    from frog_addon.experiment.compare import Comparison
    from frog_addon.experiment.ray_tasks import RUN_TASKS_FILE, RayRunTasks

    marker = tmp_path / "killed"
    lines = []
    run_tasks = RayRunTasks(cluster.address,
                            on_generation=kill_own_worker_once("skeleton-seed1", str(marker)))
    comparison = Comparison(tmp_path / "tasks", tiny_compare_settings(), log=lines.append,
                            run_tasks=run_tasks)
    rows = comparison.run().rows
    assert marker.exists(), "the skeleton run's worker was never killed"
    killed_pid = int(marker.read_text())
    finished = {line.split(":")[0]: line for line in lines if "finished on" in line}
    assert "(resumed at generation 1)" in finished["skeleton-seed1"], lines
    assert "(resumed at generation 0)" in finished["muscle-seed1"], lines
    assert_same_comparison(comparison, rows, local_comparison)
    local = local_comparison[0]
    for name in ("fitness_curves.png", "head_trajectories.png", "best/skeleton/trajectory.npz"):
        assert (comparison.folder / name).read_bytes() == (local.folder / name).read_bytes(), name
    assert not (comparison.folder / RUN_TASKS_FILE).exists()
    with pytest.raises(ProcessLookupError):
        os.kill(killed_pid, 0)
    # a rerun finds every run finished and submits no task
    before = {path: path.stat().st_mtime_ns for path in comparison.folder.glob("runs/*/*")}
    again = []
    Comparison(comparison.folder, tiny_compare_settings(), log=again.append,
               run_tasks=run_tasks).run()
    assert not any("Ray task" in line for line in again), again
    assert before == {path: path.stat().st_mtime_ns for path in comparison.folder.glob("runs/*/*")}


def test_a_run_whose_worker_dies_more_than_max_retries_times_ends_naming_it(cluster, tmp_path):
    from frog_addon.experiment.compare import Comparison
    from frog_addon.experiment.ray_tasks import RayRunTasks
    from frog_addon.experiment.settings import CompareError

    marker = tmp_path / "killed"
    run_tasks = RayRunTasks(cluster.address, max_retries=0,
                            on_generation=kill_own_worker_once("skeleton-seed1", str(marker)))
    comparison = Comparison(tmp_path / "tasks", tiny_compare_settings(), log=quiet,
                            run_tasks=run_tasks)
    with pytest.raises(CompareError, match="skeleton-seed1: its worker died on each of its 1 "):
        comparison.run()
    assert marker.exists()
    history = read_checkpoint(comparison.run_folder("skeleton", 1))[0]["history"]
    assert len(history) == 1  # the checkpoint the dead worker wrote, to resume from


def test_a_run_task_that_does_not_see_the_drivers_folder_says_so(cluster, tmp_path):
    from frog_addon.experiment.ray_tasks import evolve_run_task
    from frog_addon.sim.ray_cluster import RayBackendError

    # as on a node without the shared filesystem: no marker at that path
    with pytest.raises(RayBackendError, match="filesystem every node shares"):
        evolve_run_task(str(tmp_path), "nonce", str(tmp_path / "run"), "x", 1, 1)


def test_runs_as_tasks_needs_the_ray_backend_and_no_actor_options(tmp_path, capsys):
    from frog_addon.cli import main as cli

    out = ["--seeds", "1", "--out", str(tmp_path / "r")]
    assert cli.main(["compare", *out, "--runs-as-tasks"]) == cli.EXIT_USER_ERROR
    assert "--runs-as-tasks needs --backend ray" in capsys.readouterr().err
    assert cli.main(["compare", *out, "--runs-as-tasks", "--backend", "ray", "--chunk-size",
                     "3"]) == cli.EXIT_USER_ERROR
    assert "--chunk-size set the per-generation actors" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def evolve_until_the_cluster_is_lost(cluster, tmp_path):
    """`evolve --backend ray` until its first checkpoint, then the cluster is
    killed under it: the run folder, after the command's checks."""
    spec_path = tmp_path / "frog.json"
    save_spec(short_frog(), spec_path)
    folder = tmp_path / "run"
    evolve = subprocess.Popen(
        evolve_command(spec_path, folder, "--generations", "1000", "--backend", "ray",
                       "--address", cluster.address, "--chunk-size", "5", "--actors", "1",
                       "--ray-timeout", "3"),
        cwd=REPO_ROOT, env=cluster.env, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    try:
        # waits for the first checkpoint, however long it takes (the run has
        # 1000 generations to go): polled, since nothing announces it
        while evolve.poll() is None and not (
            (folder / CHECKPOINT_FILE).exists() and read_checkpoint(folder)[0]["history"]
        ):
            time.sleep(0.05)
        assert evolve.poll() is None, evolve.communicate()
        cluster.kill()
        stdout, stderr = evolve.communicate()
    finally:
        if evolve.poll() is None:
            evolve.kill()
    assert evolve.returncode == 1, stdout + stderr
    # one actor: the fewest busy processes on this 2-core machine while the
    # Ray generations run, where a batch's rare one-ulp glitch under load
    # (docs/engine.md, "Bit-identity") failed the comparison below
    assert "Ray backend (1 actors x 1 threads, chunks of 5 networks)" in stdout
    assert "lost the Ray cluster" in stderr
    assert f"--resume {folder}" in stderr
    return folder


def resumed_and_reference(folder, tmp_path):
    done = len(read_checkpoint(folder)[0]["history"])
    assert done >= 1
    settings = RunSettings(**{**SMALL.__dict__, "generations": done + 1})
    resumed = EvolutionRun.resume(folder, generations=settings.generations, nthread=2)
    assert resumed.run().state == "finished"
    reference = EvolutionRun.create(tmp_path / "reference", short_frog(), settings, nthread=2)
    reference.run()
    return resumed, reference


def test_the_command_line_on_a_lost_cluster_ends_with_a_checkpoint_to_resume(
    cluster, tmp_path, tmp_path_factory
):
    """The module's last test: it ends the module's cluster. The generations
    evolved on Ray before the loss, then continued locally, equal a run that
    never left this machine, bit for bit. As with the backend comparisons, a
    mismatch is checked once more, on a fresh cluster: a difference the Ray
    path makes recurs and fails; a transient one is reported as a warning."""
    ray.shutdown()  # this process lets go first: Ray would end it 60 s after the loss
    first = tmp_path / "first"
    resumed, reference = resumed_and_reference(
        evolve_until_the_cluster_is_lost(cluster, first), first)
    try:
        assert_same_run(resumed, reference)
        return
    except AssertionError as mismatch:
        warnings.warn(f"attempt 1: the resumed run differed ({mismatch}); "
                      "checking again on a fresh cluster", stacklevel=1)
    second = tmp_path / "second"
    fresh_cluster = LoopbackCluster(tmp_path_factory.mktemp("ray"))  # short: socket paths
    try:
        folder = evolve_until_the_cluster_is_lost(fresh_cluster, second)
    finally:
        fresh_cluster.kill()
    assert_same_run(*resumed_and_reference(folder, second))
