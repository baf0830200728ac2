"""Progress of a running campaign: runs done, failures, rate and ETA."""

import sys
import time


class Progress:
    def __init__(self, total, already, stream=sys.stderr, every=1.0):
        self.total, self.done, self.failed = total, already, 0
        self.new = 0
        self.stream, self.every = stream, every
        self.started = time.perf_counter()
        self.last = 0.0

    def update(self, result):
        self.done += 1
        self.new += 1
        self.failed += result["status"] != "ok"
        now = time.perf_counter()
        if now - self.last >= self.every or self.done == self.total:
            self.last = now
            print(self.line(now), file=self.stream, flush=True)

    def rate(self, now=None):
        elapsed = (now or time.perf_counter()) - self.started
        return self.new / elapsed if elapsed > 0 else 0.0

    def line(self, now=None):
        rate = self.rate(now)
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        return f"campaign: {self.done}/{self.total} runs, {self.failed} failed, {rate:.2f} runs/s, ETA {eta}"
