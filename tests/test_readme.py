"""The generated blocks of README.md and docs/results.md (hpm.report.readme): current, refreshed by
the splice, and loud about a source that is missing."""

import re
import subprocess
import sys

import pytest

from hpm.report import readme

START, END = "<!-- generated: {} -->", "<!-- end generated -->"


@pytest.mark.parametrize("page", readme.PAGES)
def test_readme_blocks_equal_their_generated_sources(repo, page):
    text = (repo / page).read_text()
    assert readme.START.search(text), f"{page} has no generated blocks"
    _, changed = readme.splice(text, repo)
    assert changed == [], f"{page} is behind {changed}: run python -m hpm.report.readme"


def test_every_figure_the_readmes_results_quote_is_in_a_generated_table(repo):
    """The README's results at a glance quote returns, intervals and scores in prose beside the
    spliced tables: each interval must stand as quoted, and each other decimal figure as a figure,
    in the summary tables a run's report wrote (copied under docs/)."""
    section = (repo / "README.md").read_text().split("## Results at a glance")[1].split("\n## ")[0]
    prose = readme.BLOCK.sub("", section)
    summaries = [path.read_text() for name in ("returns", "clustering", "table3", "claims")
                 for path in (repo / "docs").glob(f"*/**/{name}.md")]
    interval = r"-?\d+\.\d+ \[-?\d+\.\d+, -?\d+\.\d+\]"
    quoted = set(re.findall(interval, prose))
    assert quoted, "the results at a glance quote no intervals"
    assert sorted(q for q in quoted if not any(q in table for table in summaries)) == []
    figures = set(re.findall(r"-?\d+\.\d+", re.sub(interval, "", prose)))
    table_figures = set(re.findall(r"-?\d+\.\d+", "".join(summaries)))
    assert sorted(figures - table_figures) == []


def _project(tmp_path, source_text):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "table.md").write_text(source_text)
    page = tmp_path / "README.md"
    page.write_text(f"# title\n\n{START.format('docs/table.md')}\nold copy\n{END}\n\nprose after\n")
    return page


def test_the_splice_updates_a_block_after_its_source_changes(tmp_path, capsys):
    page = _project(tmp_path, "| a |\n|---|\n| 1 |\n")
    assert readme.main(["--root", str(tmp_path), "README.md", "--check"]) == 1
    assert "docs/table.md" in capsys.readouterr().err
    assert readme.main(["--root", str(tmp_path), "README.md"]) == 0
    assert page.read_text() == (f"# title\n\n{START.format('docs/table.md')}\n\n| a |\n|---|\n| 1 |\n\n{END}\n"
                                "\nprose after\n")
    assert readme.main(["--root", str(tmp_path), "README.md", "--check"]) == 0

    (tmp_path / "docs" / "table.md").write_text("| a |\n|---|\n| 2 |\n")  # the report rule writes a new table
    assert readme.main(["--root", str(tmp_path), "README.md", "--check"]) == 1
    assert "docs/table.md" in capsys.readouterr().err
    assert readme.main(["--root", str(tmp_path), "README.md"]) == 0
    assert "| 2 |" in page.read_text() and "| 1 |" not in page.read_text()
    assert page.read_text().endswith(f"{END}\n\nprose after\n")
    checked = subprocess.run([sys.executable, "-m", "hpm.report.readme", "--root", str(tmp_path), "README.md",
                              "--check"], capture_output=True, text=True)
    assert checked.returncode == 0, checked.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["README.md", "docs"]  # no temporary file left


def test_a_marker_naming_a_missing_file_is_an_error_naming_it(tmp_path, capsys):
    page = _project(tmp_path, "| a |\n")
    before = page.read_text().replace("docs/table.md", "docs/missing.md")
    page.write_text(before)
    with pytest.raises(readme.SpliceError, match="docs/missing.md"):
        readme.splice(before, tmp_path)
    assert readme.main(["--root", str(tmp_path), "README.md"]) == 2
    assert "missing.md" in capsys.readouterr().err
    assert page.read_text() == before


def test_a_marker_without_its_end_is_an_error(tmp_path):
    with pytest.raises(readme.SpliceError, match="end generated"):
        readme.splice(f"{START.format('docs/table.md')}\nno end\n", tmp_path)
