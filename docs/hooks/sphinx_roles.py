r"""An MkDocs hook: the docstrings' Sphinx roles (``:class:`~a.b.C```) shown as code.

The docstrings are written for Sphinx as well; mkdocstrings renders a role as its literal name
followed by the code, e.g. ``:func:<code>env_id</code>``. This keeps the code and drops the
role; a leading ``~`` (Sphinx: show the last component only) shortens the name.
"""

import re

_ROLE = re.compile(
    r":(?:py:)?(?:func|class|meth|data|attr|mod|exc|obj|const):<code>(~?)([^<]*)</code>")


def _code(match: re.Match) -> str:
    short, name = match.groups()
    return f"<code>{name.rsplit('.', 1)[-1] if short else name}</code>"


def on_page_content(html: str, **kwargs) -> str:
    return _ROLE.sub(_code, html)
