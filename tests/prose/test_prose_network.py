"""prose runs without network: onnxruntime's telemetry neither resolves hosts nor writes its
device id and event database under the user cache (``prose.onnx_session``)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

_PROSE = "import sys; from prose.cli import main; sys.exit(main(sys.argv[1:]))"


def _isolation() -> list[str]:
    """``unshare -n`` (no network namespace at all) where this user may create one, else nothing."""
    unshare = shutil.which("unshare")
    if unshare and subprocess.run([unshare, "-n", "true"], capture_output=True).returncode == 0:
        return [unshare, "-n"]
    return []


def test_prose_estimate_opens_no_inet_socket_and_writes_no_telemetry(tmp_path, synth, tiny_models):
    scene = synth.render(synth.random_poses(3, np.random.default_rng(1)))
    frame = tmp_path / "frame.npz"
    np.savez(frame, image=scene.image, depth=scene.depth, K=scene.K, masks=scene.ids)
    vit = tiny_models.tiny_vit(tmp_path / "vit.onnx")
    home = tmp_path / "home"
    env = {k: v for k, v in os.environ.items() if k != "ORT_DISABLE_TELEMETRY"}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"))
    trace = tmp_path / "strace.txt"
    strace = shutil.which("strace")
    tracer = [strace, "-f", "-qq", "-e", "trace=connect,sendto,sendmsg", "-o", str(trace)] if strace else []
    command = [*_isolation(), *tracer, sys.executable, "-c", _PROSE, "estimate", "--npz", str(frame),
               "--model", str(vit), "--samples", "60", "--no-sync"]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    written = sorted(str(p.relative_to(home)) for p in home.rglob("*")) if home.exists() else []
    assert not [p for p in written if "Microsoft" in p or "onnxruntime" in p], written
    if not strace:
        pytest.skip("strace not installed: checked the cache only")
    # nothing connected or sent to an internet address (a socket made only to read the MAC address
    # for a time-based UUID, as libuuid does when onnx names a file while the ViT is quantised, sends nothing)
    inet = [line for line in trace.read_text().splitlines() if "AF_INET" in line]
    assert not inet, inet[:5]
