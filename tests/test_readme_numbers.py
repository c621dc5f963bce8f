"""Every number the README's results and gap sections quote is found in a committed table."""
import re

import pandas as pd

from glaudit import claims, paths

NUMBER = re.compile(r"(?<![\w.])[-−+]?\d+\.\d+(?![\w.])|(?<![\w.])\d+ ?%")


def _sections(text: str) -> str:
    """The prose the README quotes results in: the benchmark paragraph of the front page, the
    Results section (without its generated block) and the gap section."""
    block = claims.readme_block(text) or ""
    text = text.replace(block, "")
    out = []
    for start, end in (("How far to trust a named effect", "## Layout"),
                       ("## Results", "## Training runs"),
                       ("## Sim-to-real gap diagnosis", "## Data")):
        i = text.index(start)
        out.append(text[i:text.index(end, i)])
    return "\n".join(out)


def _table_values() -> list[float]:
    values = []
    for f in paths.TABLES.glob("*.csv"):
        for cell in pd.read_csv(f, dtype=str, keep_default_na=False).to_numpy().ravel():
            values += [float(m.replace("−", "-")) for m in
                       re.findall(r"[-−]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", cell)]
    return values


def _found(token: str, values) -> bool:
    token = token.replace("−", "-").replace(" ", "")
    if token.endswith("%"):
        p = int(token[:-1])
        return any(round(100 * v) == p or round(v) == p for v in values)
    x = float(token)
    k = len(token.split(".")[1])
    return any(round(v, k) == round(x, k) or round(-v, k) == round(x, k) for v in values)


def test_every_number_the_readme_quotes_is_in_a_committed_table():
    prose = _sections((paths.ROOT / "README.md").read_text())
    values = _table_values()
    missing = [t for t in NUMBER.findall(prose) if not _found(t, values)]
    assert not missing, f"README numbers found in no committed table: {missing}"


def test_the_number_check_can_fail():
    assert not _found("123.456", [1.0, 2.5])
    assert _found("0.88", [0.877551]) and _found("47%", [0.4701])
