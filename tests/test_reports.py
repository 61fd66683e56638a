"""
The committed reports are what their logs give: docs/paper and docs/beyond written again.

Each is written from a copy of its directory, logs and all; the logs hold every search and
every simulated analysis (job_log.py), so nothing is searched or simulated again but the
seven Table 1 hand paths of docs/paper, and not a log may change. A report edited by hand,
or one left behind by a change to the code that writes it, fails here.
"""
from pathlib import Path
import shutil

from whip_analysis import beyond_report, paper_report

ROOT = Path(__file__).resolve().parents[1]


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


def test_docs_paper_is_what_its_logs_give(tmp_path):
    out = tmp_path / 'paper'
    shutil.copytree(ROOT / 'docs' / 'paper', out)
    logs = files(out / 'logs')
    paper_report.write_report(out, workers=1, report=lambda line: None)
    assert_same(out, ROOT / 'docs' / 'paper', 'whip paper')
    assert files(out / 'logs') == logs


def test_docs_beyond_is_what_its_logs_give(tmp_path):
    out, paper_logs = tmp_path / 'beyond', tmp_path / 'paper-logs'
    shutil.copytree(ROOT / 'docs' / 'beyond', out)
    shutil.copytree(ROOT / 'docs' / 'paper' / 'logs', paper_logs)
    logs = files(out / 'logs')
    beyond_report.write_report(out, paper_logs, report=lambda line: None, report_only=True)
    assert_same(out, ROOT / 'docs' / 'beyond', 'whip beyond --report-only')
    assert files(out / 'logs') == logs
