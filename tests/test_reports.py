"""
The committed reports are what their logs give: README's `whip paper; whip beyond` run again.

The line is run as a user types it, in a copy of docs/paper and docs/beyond, logs and all;
the logs hold every search and every simulated analysis (job_log.py), so nothing is searched
or simulated again but the seven Table 1 hand paths of docs/paper, and not a log may change.
A report edited by hand, or one left behind by a change to the code that writes it, fails
here.
"""
from pathlib import Path
import shlex
import shutil
import subprocess

import readme

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ('paper', 'beyond')
UNFINISHED = '**The study is not finished**'    # what `whip beyond --report-only` says


def files(directory: Path, skip: str = None) -> dict:
    return {p.relative_to(directory): p.read_bytes() for p in sorted(directory.rglob('*'))
            if p.is_file() and not (skip and p.relative_to(directory).parts[0] == skip)}


def assert_same(written: Path, committed: Path, command: str) -> None:
    """Fail naming each file of the report (text, figures, files) that differs."""
    ours, theirs = files(written, skip='logs'), files(committed, skip='logs')
    differ = sorted(str(name) for name in set(ours) | set(theirs)
                    if ours.get(name) != theirs.get(name))
    assert not differ, f'{committed.relative_to(ROOT)}: {", ".join(differ)} not what its ' \
        f'logs give: run {command}'


def as_written(command: str) -> str:
    """Return the command as the committed report was written (a study running: its logs)."""
    report = ROOT / 'docs' / 'beyond' / 'README.md'
    if command == 'whip beyond' and UNFINISHED in report.read_text():
        return f'{command} --report-only'
    return command


def test_whip_paper_and_whip_beyond_write_the_committed_reports_from_their_logs(tmp_path):
    for report in REPORTS:
        shutil.copytree(ROOT / 'docs' / report, tmp_path / 'docs' / report)
    logs = {report: files(tmp_path / 'docs' / report / 'logs') for report in REPORTS}
    for command in readme.line('whip paper; whip beyond').split('; '):
        done = subprocess.run(shlex.split(as_written(command)), cwd=tmp_path, capture_output=True,
                              text=True, timeout=500)
        assert done.returncode == 0, (command, done.stderr[-3000:])
    for report in REPORTS:
        assert_same(tmp_path / 'docs' / report, ROOT / 'docs' / report, f'whip {report}')
        assert files(tmp_path / 'docs' / report / 'logs') == logs[report], report
