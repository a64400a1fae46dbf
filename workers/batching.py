"""Dynamic batching for a policy replica shared by several simulator workers (asyncio, no Ray).

    batcher = DynamicBatcher(agent.act_many, BatchingConfig(max_batch=8, max_wait_ms=2.0))
    action, info = await batcher.submit((obs, masked_obs, instruction, decoder))

Requests wait in a bounded queue (a full queue makes callers wait: back-pressure, nothing dropped).
The first request of a batch opens a window of ``max_wait_ms``; the batch closes when the window
ends or ``max_batch`` requests are in. ``fn(list of requests) -> list of (result, info)`` runs in one
worker thread, so the event loop keeps accepting requests while a batch computes. Each response's
info gets ``queue_ms`` (submit to batch start), ``batch_ms`` (the batch's compute) and
``batch_size``. ``max_batch=1`` turns batching off: each request runs alone, in arrival order.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass


@dataclass(frozen=True)
class BatchingConfig:
    max_batch: int = 8
    max_wait_ms: float = 2.0
    max_queue: int = 64

    def __post_init__(self) -> None:
        if self.max_batch < 1 or self.max_queue < 1 or self.max_wait_ms < 0:
            raise ValueError(f"BatchingConfig needs max_batch >= 1, max_queue >= 1, max_wait_ms >= 0; got {self}")


class DynamicBatcher:
    def __init__(self, fn: Callable[[list], list], cfg: BatchingConfig = BatchingConfig()):
        self.fn, self.cfg = fn, cfg
        self._queue: asyncio.Queue | None = None
        self._worker: asyncio.Task | None = None
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="policy-batch")
        self.batches = 0  # batches run so far (for tests and stats)

    async def submit(self, request):
        if self._queue is None:
            self._queue = asyncio.Queue(maxsize=self.cfg.max_queue)
            self._worker = asyncio.get_running_loop().create_task(self._run())
        future = asyncio.get_running_loop().create_future()
        await self._queue.put((request, future, time.perf_counter()))
        return await future

    async def _collect(self) -> list:
        batch = [await self._queue.get()]
        deadline = time.perf_counter() + self.cfg.max_wait_ms / 1e3
        while len(batch) < self.cfg.max_batch:
            if not self._queue.empty():
                batch.append(self._queue.get_nowait())
                continue
            left = deadline - time.perf_counter()
            if left <= 0:
                break
            try:
                batch.append(await asyncio.wait_for(self._queue.get(), left))
            except TimeoutError:
                break
        return batch

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        while True:
            batch = await self._collect()
            start = time.perf_counter()
            try:
                results = await loop.run_in_executor(self._executor, self.fn, [r for r, _, _ in batch])
                if len(results) != len(batch):
                    raise RuntimeError(f"batched call returned {len(results)} results for {len(batch)} requests")
            except Exception as err:  # noqa: BLE001 - every waiting caller gets the error, the loop goes on
                for _, future, _ in batch:
                    if not future.done():
                        future.set_exception(err)
                continue
            self.batches += 1
            batch_ms = 1e3 * (time.perf_counter() - start)
            for (_, future, queued), (result, info) in zip(batch, results, strict=True):
                info = {**info, "queue_ms": 1e3 * (start - queued), "batch_ms": batch_ms, "batch_size": len(batch)}
                if not future.done():
                    future.set_result((result, info))
