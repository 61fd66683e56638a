"""Progress of long runs, on stderr so that stdout stays machine-readable."""
import sys
import time

BAR_WIDTH = 24


class SearchProgress:
    """A progress bar per evaluation, redrawn in place on a terminal, every 10th otherwise."""

    def __init__(self, budget: int, stream=None):
        """Progress of a search of `budget` evaluations, written to `stream` (stderr)."""
        self.budget = budget
        self.best = float('inf')
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = time.monotonic()
        self._open = False

    def __call__(self, evaluation) -> None:
        """Show one finished evaluation."""
        self.best = min(self.best, evaluation.l_star)
        done = min(evaluation.number / max(self.budget, 1), 1.0)
        bar = '#' * round(done * BAR_WIDTH)
        line = (f'[{bar:<{BAR_WIDTH}}] evaluation {evaluation.number:4d}/{self.budget}  '
                f'L* = {evaluation.l_star:.4f} m  best = {self.best:.4f} m  '
                f'{time.monotonic() - self.start:6.1f} s')
        if self.tty:
            self.stream.write('\r' + line)
            self._open = True
        elif evaluation.number % 10 == 0 or evaluation.l_star == 0.0:
            self.stream.write(line + '\n')
        self.stream.flush()

    def close(self) -> None:
        """End the line on a terminal (once)."""
        if self.tty and self._open:
            self.stream.write('\n')
            self.stream.flush()
            self._open = False
