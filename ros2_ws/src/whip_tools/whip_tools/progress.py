"""Progress of long runs, on stderr so that stdout stays machine-readable."""
import sys
import time

BAR_WIDTH = 24


class _ProgressLine:
    """One line redrawn in place on a terminal; otherwise a line at least every EVERY_S."""

    EVERY_S = 5.0

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = self._last = time.monotonic()
        self._open = False

    def show(self, line: str, now: bool = False) -> None:
        """Show `line`: in place on a terminal, else if `now` or EVERY_S since the last."""
        if self.tty:
            self.stream.write('\r' + line)
            self._open = True
        elif now or time.monotonic() - self._last >= self.EVERY_S:
            self.stream.write(line + '\n')
            self._last = time.monotonic()
        self.stream.flush()

    def close(self) -> None:
        """End the line on a terminal (once)."""
        if self.tty and self._open:
            self.stream.write('\n')
            self.stream.flush()
            self._open = False


def _bar(share: float) -> str:
    return f'[{"#" * round(min(max(share, 0.0), 1.0) * BAR_WIDTH):<{BAR_WIDTH}}]'


class SearchProgress(_ProgressLine):
    """A progress bar per evaluation: a line per evaluation of a short search, or a hit."""

    SHORT = 50          # evaluations: every one gets a line without a terminal

    def __init__(self, budget: int, stream=None):
        """Progress of a search of `budget` evaluations, written to `stream` (stderr)."""
        super().__init__(stream)
        self.budget = budget
        self.best = float('inf')

    def __call__(self, evaluation) -> None:
        """Show one finished evaluation."""
        self.best = min(self.best, evaluation.l_star)
        line = (f'{_bar(evaluation.number / max(self.budget, 1))} evaluation '
                f'{evaluation.number}, at most {self.budget}  L* = {evaluation.l_star:.4f} m  '
                f'best = {self.best:.4f} m  {time.monotonic() - self.start:6.1f} s')
        self.show(line, now=self.budget <= self.SHORT or evaluation.l_star == 0.0)


class CountProgress(_ProgressLine):
    """A bar of work done out of a total (e.g. an atlas's movements)."""

    def __init__(self, total: int, what: str, stream=None):
        """Progress towards `total` `what` (e.g. 'movements'), on `stream` (stderr)."""
        super().__init__(stream)
        self.total, self.what = total, what

    def __call__(self, done: int) -> None:
        """Show `done` of the total."""
        line = (f'{_bar(done / max(self.total, 1))} {done}/{self.total} {self.what}  '
                f'{time.monotonic() - self.start:7.1f} s')
        self.show(line, now=done >= self.total)
