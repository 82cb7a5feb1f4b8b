"""The generated blocks of README.md and docs/results.md (hpm.report.readme): current, refreshed by
the splice, and loud about a source that is missing."""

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
