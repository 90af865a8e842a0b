"""Run under torchrun (2 CPU processes, gloo): one backward pass of the real trainer on its share of step 0's
global batch; rank 0 saves the (DDP-averaged) gradients for test_ddp.py to compare with a single process."""

import json
import sys

import torch

from factr_act.trainer import Trainer, distributed_context
from factr_api.config import validate_job
from factr_api.plugins import make_plugin_manager


def gradients(trainer: Trainer) -> dict:
    batch = next(iter(trainer.make_loader(0, 1)))
    loss, _ = trainer.loss_on(batch, 0)
    trainer.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    return {n: p.grad.detach().clone() for n, p in trainer.module.named_parameters() if p.grad is not None}


def main(job_file: str, out_file: str) -> None:
    torch.set_num_threads(1)
    registry = make_plugin_manager().registry
    job = validate_job(json.load(open(job_file)), registry)
    rank, world, device = distributed_context("cpu")
    trainer = Trainer(job, registry, job.train.dataset, job.train.output, rank, world, device=device)
    grads = gradients(trainer)
    if rank == 0:
        torch.save({"world": world, "grads": grads}, out_file)
    torch.distributed.barrier()
    torch.distributed.destroy_process_group()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
