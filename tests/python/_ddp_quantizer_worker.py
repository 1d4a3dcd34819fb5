"""Worker for test_vq.test_ddp_keeps_one_codebook (kept apart so spawned processes import little)."""
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "export"))

import torch  # noqa: E402
import torch.distributed as dist  # noqa: E402

from motionscribe.models.vq.quantizer import EMAQuantizer  # noqa: E402


def run(rank, world, port, data, out_dir):
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    torch.set_num_threads(1)
    dist.init_process_group("gloo", rank=rank, world_size=world)
    torch.manual_seed(rank)  # different local RNG: the broadcast must still keep codebooks equal
    q = EMAQuantizer(4, 3, decay=0.5, dead_after=2).train()
    for step in range(data.shape[0]):
        q(data[step][rank])
    torch.save(q.codebook.clone(), Path(out_dir) / f"rank{rank}.pt")
    dist.destroy_process_group()
