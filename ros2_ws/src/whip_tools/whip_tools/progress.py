"""Progress lines for long runs, on stderr so that stdout stays machine-readable."""
import sys


class SearchProgress:
    """One line per evaluation, rewritten in place on a terminal, every 10th otherwise."""

    def __init__(self, budget: int, stream=sys.stderr):
        self.budget = budget
        self.best = float('inf')
        self.stream = stream
        self.tty = stream.isatty()

    def __call__(self, evaluation) -> None:
        self.best = min(self.best, evaluation.l_star)
        line = (f'evaluation {evaluation.number:4d}/{self.budget}  L* = {evaluation.l_star:.4f} m'
                f'  best = {self.best:.4f} m  ({evaluation.wall_s:.2f} s)')
        if self.tty:
            self.stream.write('\r' + line)
        elif evaluation.number % 10 == 0 or evaluation.l_star == 0.0:
            self.stream.write(line + '\n')
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write('\n')
            self.stream.flush()
