"""The shared step loop under DDP: rank 0's clock decides when the time budget is spent, for every rank."""
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch

WORKER = Path(__file__).with_name("_ddp_loop_worker.py")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_ranks_stop_at_the_same_step_when_their_clocks_disagree(tmp_path):
    """Rank 0's clock spends the 5-minute budget after 5 steps, rank 1's (3x faster) after 2: had each rank
    read its own clock, rank 1 would leave while rank 0 waits for it in the next gradient all-reduce (a hang,
    or an error once rank 1's process is gone)."""
    port = _free_port()
    procs = []
    for rank, minutes_per_step in ((0, 1.0), (1, 3.0)):
        env = {**os.environ, "MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "WORLD_SIZE": "2",
               "RANK": str(rank), "LOCAL_RANK": str(rank), "OMP_NUM_THREADS": "1"}
        procs.append(subprocess.Popen([sys.executable, str(WORKER), str(tmp_path), str(minutes_per_step)], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
    outputs = []
    try:
        for proc in procs:
            outputs.append(proc.communicate(timeout=90)[0])
    except subprocess.TimeoutExpired:
        for proc in procs:
            proc.kill()
        pytest.fail("the ranks hung (one stopped before the other)")
    assert [p.returncode for p in procs] == [0, 0], "\n".join(outputs)
    ranks = [json.loads((tmp_path / f"rank{r}.json").read_text()) for r in range(2)]
    assert ranks == [{"steps": 5, "final": False}] * 2
    assert torch.load(tmp_path / "ckpt" / "toy" / "latest.pt", weights_only=False)["step"] == 5
    assert not (tmp_path / "ckpt" / "toy" / "final.pt").exists()
