"""The pipeline report's HTML page (``studies.pipeline.report.html_page``), on a small text."""

from __future__ import annotations

import base64
import re

from studies.pipeline.report import html_page

# the smallest valid PNG (1 x 1 pixel, grey)
PNG = base64.b64decode(
    "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAAAAAA6fptVAAAACklEQVR4nGNgAAAAAgABSK+kcQAAAABJRU5ErkJggg==")

TEXT = """# Pipeline report: sample

Status: **complete with failures**. Run `python -m studies.pipeline` again; 3 < 4 & <b>raw</b>.

| set | cohesion [Pa] | ffc |
|---|---|---|
| central | 1048 [-474, 2570] | **1.07** |
| low | 984 | `n/a` |

### Yield locus

![yield locus](locus.png)

### FEM check

![FEM check](fem_check.png)

* `report.md`: this report
"""


def _page(tmp_path):
    (tmp_path / "locus.png").write_bytes(PNG)
    return html_page(TEXT, tmp_path)


def test_page_is_self_contained_html(tmp_path):
    page = _page(tmp_path)
    assert page.startswith("<!DOCTYPE html><html><head><meta charset='utf-8'>")
    assert page.rstrip().endswith("</body></html>")
    assert "<h1>Pipeline report: sample</h1>" in page and "<h3>Yield locus</h3>" in page
    # nothing refers to another file: every src is a data URI, no link to a stylesheet
    assert re.findall(r'src="([^"]*)"', page) and all(
        src.startswith("data:") for src in re.findall(r'src="([^"]*)"', page))
    assert "<link" not in page and "<script" not in page


def test_table_bold_code_and_escaping(tmp_path):
    page = _page(tmp_path)
    table = page[page.index("<table>"):page.index("</table>")]
    assert re.findall(r"<th>(.*?)</th>", table) == ["set", "cohesion [Pa]", "ffc"]
    assert re.findall(r"<td>(.*?)</td>", table) == [
        "central", "1048 [-474, 2570]", "<strong>1.07</strong>", "low", "984", "<code>n/a</code>"]
    assert "<strong>complete with failures</strong>" in page
    assert "<code>python -m studies.pipeline</code>" in page
    assert "<li><code>report.md</code>: this report</li>" in page
    # raw HTML in the text (an error message, a file name) is shown, not interpreted
    assert "3 &lt; 4 &amp; &lt;b&gt;raw&lt;/b&gt;" in page and "<b>raw</b>" not in page


def test_existing_image_is_embedded_and_missing_one_named(tmp_path):
    page = _page(tmp_path)
    embedded = re.findall(r'<img alt="([^"]*)" src="data:image/png;base64,([^"]+)"', page)
    assert [alt for alt, _ in embedded] == ["yield locus"]
    assert base64.b64decode(embedded[0][1]) == PNG
    assert page.count("data:image/png;base64,") == 1
    assert "<p>Missing figure: <code>fem_check.png</code> was not produced.</p>" in page
    assert page.count("Missing figure") == 1


def test_image_outside_the_folder_is_missing(tmp_path):
    (tmp_path / "locus.png").write_bytes(PNG)
    elsewhere = tmp_path / "other"
    elsewhere.mkdir()
    page = html_page(TEXT, elsewhere)          # the same text, read against another folder
    assert "data:image/png;base64," not in page
    assert page.count("Missing figure") == 2
