"""DDP through torchrun with 2 CPU processes on gloo gives the gradients of one process on the whole batch."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

HERE = Path(__file__).parent


def test_two_process_gradients_equal_single_process(registry, tiny_dataset, tmp_path, make_job):
    import importlib.util

    if not torch.distributed.is_available() or not torch.distributed.is_gloo_available():
        pytest.skip("torch built without gloo")
    torchrun = shutil.which("torchrun", path=str(Path(sys.executable).parent)) or shutil.which("torchrun")
    if torchrun is None:
        pytest.skip("torchrun not found")
    # augmentation on, partial chunks at episode ends: both must be handled as one global batch
    job = make_job(registry, tiny_dataset, tmp_path / "out", batch_size=8, steps=1)
    job_file = tmp_path / "job.json"
    job_file.write_text(json.dumps(job.model_dump(mode="json", exclude_none=True)))
    out = tmp_path / "ddp.pt"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.run([torchrun, "--standalone", "--nproc_per_node", "2", str(HERE / "ddp_gradients.py"),
                           str(job_file), str(out)], capture_output=True, text=True, env=env, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    ddp = torch.load(out)
    assert ddp["world"] == 2

    spec = importlib.util.spec_from_file_location("ddp_gradients", HERE / "ddp_gradients.py")
    helper = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(helper)
    from factr_act.trainer import Trainer

    single = helper.gradients(Trainer(job, registry, tiny_dataset, tmp_path / "single"))
    assert set(single) == set(ddp["grads"])
    for name, g in single.items():
        torch.testing.assert_close(ddp["grads"][name], g, rtol=1e-4, atol=1e-6, msg=name)
    assert any(float(g.abs().sum()) > 0 for g in single.values())
