"""Every Ray the project starts listens on loopback only, with token
authentication on: the example's cluster (examples/ray_cluster.sh) and the
private Ray of `evolve --backend ray` without --address (ray.init()).

Each test runs the real command and, until it ends, lists the listening TCP
sockets with `ss -ltnp` (iproute2), keeping those of the command's processes
and their descendants (Ray's GCS, raylet, agents, workers, actors and the
driver); every one must be on 127.0.0.0/8 or ::1.
"""

import ipaddress
import os
import re
import secrets
import subprocess
import sys
from pathlib import Path

from frogs import short_frog

from frog_addon.model.spec import save_spec

REPO_ROOT = Path(__file__).resolve().parents[2]
_SOCKET_LINE = re.compile(r"^LISTEN\s+\d+\s+\d+\s+(\S+):(\d+)\s+\S+\s*(.*)$")
_USER = re.compile(r'\("([^"]*)",pid=(\d+),')


def listening_sockets() -> list[tuple[int, str, str]]:
    """(pid, process name, local address) of every listening TCP socket."""
    output = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True,
                            check=True).stdout
    sockets = []
    for line in output.splitlines():
        match = _SOCKET_LINE.match(line.strip())
        if match is None:
            continue
        host, _port, users = match.groups()
        for name, pid in _USER.findall(users):
            sockets.append((int(pid), name, host.strip("[]")))
    return sockets


def descendants(root: int) -> set[int]:
    """root and every process below it (from /proc's parent links)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:  # ended meanwhile
            continue
        parent = int(stat[stat.rindex(")") + 2 :].split()[1])
        children.setdefault(parent, []).append(int(entry.name))
    found, queue = set(), [root]
    while queue:
        pid = queue.pop()
        found.add(pid)
        queue.extend(children.get(pid, ()))
    return found


def is_loopback(host: str) -> bool:
    try:
        address = ipaddress.ip_address(host)
    except ValueError:  # "*": every interface
        return False
    if isinstance(address, ipaddress.IPv6Address) and address.ipv4_mapped is not None:
        address = address.ipv4_mapped
    return address.is_loopback


def environment_of(pid: int) -> dict[str, str]:
    try:
        raw = Path(f"/proc/{pid}/environ").read_bytes()
    except OSError:
        return {}
    pairs = (item.split(b"=", 1) for item in raw.split(b"\0") if b"=" in item)
    return {key.decode(): value.decode(errors="replace") for key, value in pairs}


def watch(command, env, cwd):
    """Run command to its end; return (result, {(pid, name): addresses},
    {name: RAY_AUTH_MODE}) for the sockets its process tree listened on."""
    process = subprocess.Popen([str(part) for part in command], cwd=cwd, env=env, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    seen: dict[tuple[int, str], set[str]] = {}
    auth: dict[str, str | None] = {}
    try:
        # stdout goes to a reader thread's buffer so that the pipe never fills
        import threading

        lines: list[str] = []
        reader = threading.Thread(target=lambda: lines.extend(process.stdout), daemon=True)
        reader.start()
        while process.poll() is None:
            family = descendants(process.pid)
            for pid, name, host in listening_sockets():
                if pid in family:
                    if (pid, name) not in seen:
                        auth[name] = environment_of(pid).get("RAY_AUTH_MODE")
                    seen.setdefault((pid, name), set()).add(host)
            try:
                process.wait(timeout=0.2)  # the next look at the sockets
            except subprocess.TimeoutExpired:
                pass
        reader.join()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    return process.returncode, "".join(lines), seen, auth


def assert_loopback_only(seen):
    names = {name for _pid, name in seen}
    assert "gcs_server" in names and "raylet" in names, seen
    assert any(name.startswith("ray::") for name in names), seen  # workers, agents
    outside = {key: hosts for key, hosts in seen.items()
               if not all(is_loopback(host) for host in hosts)}
    assert not outside, f"Ray listens beyond loopback: {outside}"


def test_loopback_is_told_from_every_other_address():
    for host in ("127.0.0.1", "127.0.1.1", "::1", "::ffff:127.0.0.1"):
        assert is_loopback(host), host
    for host in ("*", "0.0.0.0", "::", "192.0.2.2", "::ffff:192.0.2.2", "10.0.0.1"):
        assert not is_loopback(host), host


def test_the_example_cluster_listens_on_loopback_only_with_token_authentication(tmp_path):
    env = dict(os.environ, FROG_EXAMPLE_QUICK="1", PYTHON=sys.executable)
    for variable in ("RAY_ADDRESS", "RAY_AUTH_MODE", "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH"):
        env.pop(variable, None)
    status, output, seen, auth = watch(
        ["bash", REPO_ROOT / "examples" / "ray_cluster.sh", tmp_path / "run"], env, tmp_path)
    assert status == 0, output[-3000:]
    assert "finished: 1/1 generations" in output
    assert_loopback_only(seen)
    assert auth["gcs_server"] == "token" and auth["raylet"] == "token", auth


def test_a_private_ray_of_the_command_line_listens_on_loopback_only(tmp_path):
    """`evolve --backend ray`, no --address and no cluster to find: the Ray
    that ray.init() starts for the command, with token authentication."""
    spec_path = tmp_path / "frog.json"
    save_spec(short_frog(), spec_path)
    token = tmp_path / "auth_token"
    token.write_text(secrets.token_hex(32))
    ray_temp = Path(f"/tmp/rl{secrets.token_hex(4)}")  # Ray's socket paths must stay short
    ray_temp.mkdir()
    env = dict(os.environ, RAY_TMPDIR=str(ray_temp), RAY_AUTH_MODE="token",
               RAY_AUTH_TOKEN_PATH=str(token))
    for variable in ("RAY_ADDRESS", "RAY_AUTH_TOKEN", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"):
        env.pop(variable, None)
    try:
        status, output, seen, auth = watch(
            [sys.executable, "-m", "frog_addon", "evolve", "--spec", spec_path, "--mode",
             "skeleton", "--hidden", "3", "--subpop-size", "4", "--trials", "2",
             "--generations", "1", "--seed", "5", "--no-replay", "--out", tmp_path / "run",
             "--backend", "ray"], env, REPO_ROOT)
    finally:
        subprocess.run(["rm", "-rf", str(ray_temp)], check=False)
    assert status == 0, output[-3000:]
    assert "Started a local Ray instance." in output
    assert_loopback_only(seen)
    assert auth["gcs_server"] == "token", auth
